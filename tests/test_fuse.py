"""The generated fused steps (autopilot.theory.fuse) against their one source, to the bit, on random inputs that reach
the throws, the throttle stops, the speed protection, the zero-g guard and the singularity; and the generator's
refusals."""

from __future__ import annotations

from pathlib import Path

import pytest
import random_inputs

from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.theory.fuse import FuseError, fuse
from autopilot.laws.interface import SingularityReached, SurfaceLimits, TrimCommands
from autopilot.laws.paper.six_dof import HostAutopilot, HostConfig
from autopilot.models.derivatives import Derivatives

MODELS = Path(__file__).resolve().parents[1] / "jsbsim_models"
TRIM = TrimCommands(elevator_rad=-0.02, aileron_rad=0.001, rudder_rad=0.002, throttle_norm=0.6, vt_fps=400.0,
                    gamma_rad=0.0, psi_rad=0.3, alpha_rad=0.05)
LIMITS = (SurfaceLimits(-0.3, 0.2, 1.0), SurfaceLimits(-0.25, 0.25), SurfaceLimits(-0.3, 0.3))


def _same(law, composed, n=2000, seed=1):
    singular = 0
    for s, x, gc, pc in random_inputs.host_inputs(law, n, seed):
        try:
            ref = composed(law, s, x, gc, pc)
        except SingularityReached as exc:
            with pytest.raises(SingularityReached) as got:
                law.step(s, x, gc, pc)
            assert str(got.value) == str(exc)
            singular += 1
            continue
        assert repr(law.step(s, x, gc, pc)) == repr(ref)
    return singular


@pytest.mark.parametrize("ac, cfg", [
    ("c172p", DirectHostConfig()), ("737", DirectHostConfig()), ("T38", DirectHostConfig()),
    ("c172p", DirectHostConfig(alpha_dot="blend")), ("c172p", DirectHostConfig(rudder="beta-hold")),
    ("737", DirectHostConfig(rudder="none", limits=False)), ("737", DirectHostConfig(autothrottle=False)),
    ("c172p", DirectHostConfig(speed_protection=None)), ("737", DirectHostConfig(det_floor_g=0.5)),
    ("c172p", DirectHostConfig.robust()),
])
def test_fused_direct_step_is_the_composed_step_to_the_bit(ac, cfg):
    d = Derivatives.load(MODELS / ac / "derivatives.toml")
    law = HostDirectAutopilot(d, TRIM, LIMITS, cfg)
    assert law.step.__func__ is not HostDirectAutopilot.step  # the instance flies the generated form
    _same(law, HostDirectAutopilot.step)


@pytest.mark.parametrize("cfg", [
    HostConfig(), HostConfig.robust(), HostConfig(rudder="beta-hold"), HostConfig(rudder="A4"),
    HostConfig(rates="model", alpha_dot="measured", integral=False), HostConfig(rates="kinematic-blend"),
    HostConfig(limits=False, autothrottle=False, guard=None), HostConfig(alpha_q_correction=True),
], ids=lambda c: "cfg")
def test_fused_two_loop_step_is_the_composed_step_to_the_bit(cfg):
    d = Derivatives.load(MODELS / "f16" / "derivatives.toml")
    law = HostAutopilot(d, TRIM, LIMITS, cfg)
    assert law.step.__func__ is not HostAutopilot.step
    _same(law, HostAutopilot.step)


def test_the_generated_source_inlines_and_specializes():
    d = Derivatives.load(MODELS / "c172p" / "derivatives.toml")
    law = HostDirectAutopilot(d, TRIM, LIMITS)
    src = law.step.__func__.__fused_source__
    # no call left to the pieces it inlines, no configuration read at run time
    for call in ("at.step(", "sp.limit(", "law.core(", "clip(", "wrap_pi(", "self.config", "cfg."):
        assert call not in src, call


def _early_return(a):
    if a > 0:
        return a
    return -a


def _uses(a):
    b = _early_return(a)
    return b


def test_fuse_refuses_what_it_cannot_inline():
    with pytest.raises(FuseError, match="'return' before the last statement"):
        fuse(_uses, {"_early_return": _early_return})

    def cond(a):
        b = 1.0 + (a if a > 0 else _abs(a))
        return b

    with pytest.raises(FuseError, match="IfExp"):
        fuse(cond, {"_abs": _abs})


def _abs(a):
    b = -a if a < 0 else a
    return b


def test_a_conditional_expression_assigned_whole_is_inlined_as_an_if():
    """``x = f(a) if c else g`` (the whole value of an assignment) is the if/else statement that assigns x in
    each branch: only the taken branch's call runs, as in the expression."""
    _CALLS.clear()
    fused = fuse(_cond, {"_abs": _abs})
    assert "_abs(" not in fused.__fused_source__ and "if a > 0:" in fused.__fused_source__
    assert (fused(2.0), fused(-2.0)) == (_cond(2.0), _cond(-2.0)) == (2.0, -1.0)
    assert _CALLS == [2.0, 2.0]  # once per evaluation of the taken branch, never for the other


_CALLS: list[float] = []


def _count(a):
    _CALLS.append(a)
    return a


def _cond(a):
    b = _abs(_count(a)) if a > 0 else -1.0
    return b


def test_a_source_that_does_not_match_the_loaded_function_is_refused_and_the_law_flies_composed(monkeypatch):
    """A source file edited under a running process hands inspect other lines: fuse refuses them (name and
    arguments checked against the loaded code) and the law falls back to its composed step, with a warning."""
    import inspect as _inspect

    from autopilot.theory import fuse as fuse_mod

    real = _inspect.getsource
    monkeypatch.setattr(fuse_mod, "_INLINED", {})  # an edited file misses the cache (its size / mtime changed)
    monkeypatch.setattr(fuse_mod.inspect, "getsource",
                        lambda fn: real(_early_return) if getattr(fn, "__name__", "") == "limit" else real(fn))
    d = Derivatives.load(MODELS / "f16" / "derivatives.toml")
    with pytest.warns(RuntimeWarning, match="not fused"):
        law = HostAutopilot(d, TRIM, LIMITS, HostConfig())
    assert law.step.__func__ is HostAutopilot.step
