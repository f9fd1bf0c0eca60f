"""The speed protection's energy bound written once (:func:`autopilot.laws.common.speed_protection.energy_bound_rad`)
and inlined by :func:`autopilot.theory.fuse.fuse` (:func:`autopilot.theory.fuse.inlinable`): what it says
physically, and the fused / compiled forms against the Python source on states where each of its three uses acts
(the reference margin's and the stall floor's climb bounds, the descent bound)."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import pytest
import random_inputs

from autopilot.conventions import G_FTPS2, KT_TO_FPS
from autopilot.laws.common.speed_protection import SpeedProtection, energy_bound_rad
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.laws.interface import SingularityReached, SurfaceLimits, TrimCommands
from autopilot.models.derivatives import Derivatives
from autopilot.theory import compiled
from autopilot.theory.fuse import fuse, inlinable

MODELS = Path(__file__).resolve().parents[1] / "jsbsim_models"
needs_cc = pytest.mark.skipif(compiled.unavailable() is not None, reason=f"{compiled.unavailable()}: nothing compiles")
VT_REF_FPS = 400.0


def test_the_bound_is_the_path_angle_of_the_allowed_speed_change():
    """``sin(gamma_max) = sin(gamma) + (vt_dot + k_v (vt - vt_target)) / g``: at the target speed with no decay the
    bound is the current path; a decay already at the allowed rate ``k_v (vt - target)`` also leaves it there; each
    ft/s^2 of allowed deceleration is 1/g of sin(gamma) more; beyond what the energy allows it saturates at
    +-90 deg."""
    g = math.radians(3.0)
    assert energy_bound_rad(g, 0.0, 0.2, 300.0, 300.0) == pytest.approx(g, abs=1e-15)
    assert energy_bound_rad(g, -0.2 * 20.0, 0.2, 320.0, 300.0) == pytest.approx(g, abs=1e-15)
    up = energy_bound_rad(g, 0.0, 0.2, 320.0, 300.0)
    assert math.sin(up) - math.sin(g) == pytest.approx(0.2 * 20.0 / G_FTPS2, rel=1e-12)
    assert energy_bound_rad(g, 0.0, 0.2, 600.0, 300.0) == pytest.approx(math.pi / 2, abs=1e-15)
    assert energy_bound_rad(g, 0.0, 0.2, 0.0, 300.0) == pytest.approx(-math.pi / 2, abs=1e-15)


SP = {
    "reference": SpeedProtection(),
    "stall": SpeedProtection(stall_factor=1.3, stall_speed_fps=200.0, stall_gust_factor=1.0, stall_rate_g=0.5,
                             margin_fraction=0.2, trigger_fraction=1.0, rate_g=0.3),
    "smooth": SpeedProtection(smooth_release=True, rate_g=0.3, margin_fraction=0.2),
}

# (gamma_cmd, gamma, vt, throttle, state, phi, load_g): which bound acts, with the expected target's speed
CASES = {
    "climb": (0.1, 0.05, 300.0, 1.0, (310.0, 0.06, -0.05), 0.3, 1.2),
    "descent": (-0.1, -0.05, 500.0, 0.0, (498.0, 0.05, -0.06), -0.2, 0.9),
}


def _target(sp, case):
    """The speed the acting bound aims at (module docstring of speed_protection), from the configuration."""
    gc, g, vt, thr, state, phi, load_g = CASES[case]
    margin = sp.margin_fraction * VT_REF_FPS if sp.margin_fraction > 0 else sp.margin_kt * KT_TO_FPS
    if case == "descent":
        return VT_REF_FPS + margin
    if sp.stall_factor > 0 and sp.stall_speed_fps > 0:
        level = sp.stall_factor * sp.stall_speed_fps / math.sqrt(max(abs(math.cos(phi)), 0.5))
        return max(level, sp.stall_gust_factor * sp.stall_speed_fps * math.sqrt(min(load_g, 4.0)))
    return VT_REF_FPS - margin


@needs_cc
@pytest.mark.parametrize("name", sorted(SP))
@pytest.mark.parametrize("case", sorted(CASES))
def test_fused_and_compiled_limit_equal_the_source_where_each_bound_acts(name, case):
    """The bound under test sits 0.002 rad beyond its energy bound (of the target speed the configuration gives),
    so it moves towards it at 0.002 / tau_s (below the tightening rate): that asserts the value of the bound the
    step computed; the fused and compiled steps give the source's outputs (1e-12, and in fact to the bit)."""
    sp = SP[name]
    fused = fuse(SpeedProtection.limit, {}, instance=sp).__get__(sp)
    src = fused.__func__.__fused_source__
    assert "energy_bound_rad" not in src and src.count("max(-1.0, min(1.0,") == 3
    fast, _ = compiled.compiled_step(fused, (None, None, None, None, None, 3, None, None))
    gc, g, vt, thr, state, phi, load_g = CASES[case]
    vt_dot = (vt - state[0]) / sp.tau_s
    bound = energy_bound_rad(g, vt_dot, sp.k_v_1_s, vt, _target(sp, case))
    i, off = (1, 0.002) if case == "climb" else (2, -0.002)
    state = tuple(bound + off if k == i else v for k, v in enumerate(state))
    ref = SpeedProtection.limit(sp, gc, g, vt, VT_REF_FPS, thr, state, phi, load_g)
    for step in (fused, fast):
        got = step(gc, g, vt, VT_REF_FPS, thr, state, phi, load_g)
        assert got[1] == ref[1] and all(abs(a - b) <= 1e-12 for a, b in zip((got[0], *got[2]), (ref[0], *ref[2])))
        assert repr(got) == repr(ref)  # and to the bit: the same operations in the same order
    # the bound acted: the command is limited to it, and it moves towards the energy bound of the target speed
    clear = math.radians(sp.clearance_deg)
    park = max(g, gc) + clear if case == "climb" else min(g, gc) - clear
    assert (bound < park) if case == "climb" else (bound > park)
    assert ref[1] is True and ref[0] == state[i]
    assert ref[2][i] == pytest.approx(-off / sp.tau_s, abs=1e-12)


@needs_cc
def test_the_stall_based_host_law_compiles_and_equals_its_source():
    """The direct law with the stall-based form acting (the turbulence configuration with a trim stall speed, which
    the shared trim of the other compiled tests does not carry): composed, fused and C steps on random inputs that
    take the limit both ways."""
    trim = TrimCommands(elevator_rad=-0.02, aileron_rad=0.001, rudder_rad=0.002, throttle_norm=0.6, vt_fps=400.0,
                        gamma_rad=0.0, psi_rad=0.3, alpha_rad=0.05, stall_speed_fps=250.0)
    limits = (SurfaceLimits(-0.3, 0.2, 1.0), SurfaceLimits(-0.25, 0.25), SurfaceLimits(-0.3, 0.3))
    law = HostDirectAutopilot(Derivatives.load(MODELS / "c172p" / "derivatives.toml"), trim, limits,
                              DirectHostConfig.robust())
    assert law._speed_protection.stall_speed_fps == 250.0  # noqa: SLF001 - the stall-based form is the one flying
    fast, _ = compiled.compiled_step(law.step, (12, len(law.initial_state()), None, None))
    limited = set()
    for s, x, gc, pc in random_inputs.host_inputs(law, 1500, 5, direct_layout=True):
        try:
            ref = HostDirectAutopilot.step(law, s, x, gc, pc)
        except SingularityReached:
            continue
        assert repr(law.step(s, x, gc, pc)) == repr(ref) == repr(fast(s, x, gc, pc))
        limited.add(ref[0][9])
    assert limited == {True, False}


@inlinable
def _twice(a):
    b = a + a
    return b


def _calls_marked(a):
    c = _twice(a) * 3.0
    return c


def test_fuse_inlines_a_marked_function_without_an_entry():
    f = fuse(_calls_marked, {})
    assert "_twice" not in f.__fused_source__ and f(1.5) == _calls_marked(1.5) == 9.0

    def shadowed(a):
        _twice = abs  # noqa: N806 - a local of that name is not the marked function
        return _twice(a)

    assert "_twice(a)" in fuse(shadowed, {}).__fused_source__


def test_replacing_the_stall_speed_keeps_one_source():
    """The host replaces the stall speed per flight (dataclasses.replace): the fused form follows it."""
    sp = replace(SP["stall"], stall_speed_fps=200.0)
    fused = fuse(SpeedProtection.limit, {}, instance=sp).__get__(sp)
    args = CASES["climb"][:3] + (VT_REF_FPS,) + CASES["climb"][3:]
    assert repr(fused(*args)) == repr(SpeedProtection.limit(sp, *args))
