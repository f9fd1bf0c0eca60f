"""The altitude-scheduled direct law (:class:`autopilot.laws.direct.law.ScheduledDirectAutopilot`, the 737's gain
scheduling) fused and compiled to C: its per-step interpolation (:meth:`Schedule.at`, plain arithmetic on tuples of
floats, loops unrolled by the specializer) is inlined, so the C step flies it (before: "flying the Python law step:
... global '_known10' (tuple) is not a number"). The C and fused steps equal the composed Python step to the bit on
random states at altitudes inside and outside the grid, and :meth:`Schedule.at` equals the numpy interpolation it
replaced to the bit."""

from __future__ import annotations

import dataclasses
import warnings
from pathlib import Path

import numpy as np
import pytest
import random_inputs

from autopilot.host import law_backend
from autopilot.laws.direct.law import Schedule
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.laws.interface import SingularityReached, SurfaceLimits, TrimCommands
from autopilot.models.derivatives import Derivatives
from autopilot.theory import compiled

MODELS = Path(__file__).resolve().parents[1] / "jsbsim_models"
TRIM = TrimCommands(elevator_rad=-0.02, aileron_rad=0.001, rudder_rad=0.002, throttle_norm=0.6, vt_fps=400.0,
                    gamma_rad=0.0, psi_rad=0.3, alpha_rad=0.05)
LIMITS = (SurfaceLimits(-0.3, 0.2, 1.0), SurfaceLimits(-0.25, 0.25), SurfaceLimits(-0.3, 0.3))
needs_cc = pytest.mark.skipif(compiled.unavailable() is not None, reason=f"{compiled.unavailable()}: nothing compiles")


def _points(n: int = 3):
    """``n`` grid points 2500 ft apart from 20000 ft: the 737's stored derivatives with the short-period, roll and
    yaw terms moved by up to 20 % (a schedule whose rows differ in every column the law reads)."""
    d = Derivatives.load(MODELS / "737" / "derivatives.toml")
    out = []
    for i in range(n):
        f = 1.0 + 0.1 * i
        out.append((20000.0 + 2500.0 * i, dataclasses.replace(d, Z_alpha=d.Z_alpha * f, M_q=d.M_q / f,
                                                             M_alpha=d.M_alpha * f, L_p=d.L_p / f, N_r=d.N_r * f,
                                                             N_beta=d.N_beta / f)))
    return tuple(out)


def _numpy_at(sch: Schedule, altitude_ft: float):
    """The interpolation :meth:`Schedule.at` replaced (numpy arrays, searchsorted), kept here as the reference."""
    hs = sch.altitudes_ft
    law, rud = np.array(sch.law_rows), np.array(sch.rudder_rows)
    h = min(max(altitude_ft, hs[0]), hs[-1])
    i = min(int(np.searchsorted(hs, h, side="right")) - 1, len(hs) - 2)
    w = (h - hs[i]) / (hs[i + 1] - hs[i])
    return (tuple(((1.0 - w) * law[i] + w * law[i + 1]).tolist()),
            tuple(((1.0 - w) * rud[i] + w * rud[i + 1]).tolist()))


@pytest.mark.parametrize("n", [2, 3, 5])
def test_schedule_at_is_the_numpy_interpolation_to_the_bit(n):
    law = HostDirectAutopilot(_points(n)[0][1], TRIM, LIMITS, DirectHostConfig(schedule=_points(n))).law
    sch = law.schedule
    hs = sch.altitudes_ft
    grid = [hs[0] - 3000.0, *hs, hs[-1] + 1.0] + list(np.linspace(hs[0] - 10.0, hs[-1] + 10.0, 97))
    for h in grid:
        assert repr(sch.at(float(h))) == repr(_numpy_at(sch, float(h))), h
    # between two points the rows are weighted by the distance to each (a physical check of the weights)
    mid = sch.at(0.25 * hs[0] + 0.75 * hs[1])
    assert mid[0] == pytest.approx(tuple(0.25 * a + 0.75 * b for a, b in zip(sch.law_rows[0], sch.law_rows[1])),
                                   rel=1e-12)


@needs_cc
@pytest.mark.parametrize("rudder", ["yaw-moment-pid", "none"])
def test_the_scheduled_law_compiles_and_equals_the_python_step(rudder):
    pts = _points(3)
    law = HostDirectAutopilot(pts[0][1], TRIM, LIMITS, DirectHostConfig(schedule=pts, rudder=rudder))
    assert law.law.rudder_choice.form == rudder
    src = law.step.__func__.__fused_source__
    assert "schedule" not in src and "for " not in src and " is None" not in src  # inlined, unrolled, folded
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "flying the Python law step"
        step, backend, note = law_backend.select_step(law, 12)
    assert (backend, note) == ("c", "")
    rng = np.random.default_rng(3)
    n = raised = 0
    for s, x, gc, pc in random_inputs.host_inputs(law, 800, 9, direct_layout=True):
        s = s[:11] + (float(rng.uniform(17000.0, 28000.0)),)  # in the grid and beyond each end
        try:
            ref = HostDirectAutopilot.step(law, s, x, gc, pc)
        except SingularityReached as exc:
            for f in (law.step, step):
                with pytest.raises(SingularityReached) as got:
                    f(s, x, gc, pc)
                assert str(got.value) == str(exc)
            raised += 1
            continue
        assert repr(law.step(s, x, gc, pc)) == repr(ref) == repr(step(s, x, gc, pc)), s
        n += 1
    assert n > 700 and law_backend.fallbacks(step) == raised
    # the altitude moves the law: the same state at two altitudes gives other surfaces
    s = (0.001, 0.0, 0.0, 0.0, 0.05, 0.0, 0.0005, 0.0, 0.0, 0.3, 400.0)
    x = law.initial_state()
    lo, hi = step(s + (20000.0,), x, 0.001, 0.3), step(s + (25000.0,), x, 0.001, 0.3)
    assert not lo[0][5] and not hi[0][5], (lo, hi)  # away from the throws
    assert lo[0][0] != hi[0][0] and lo[0][1] != hi[0][1], (lo, hi)
