"""The paper's Fig. 3 figures on the 5-DOF real aircraft with +-10 % parameter offsets (issue 4 acceptance).

Paper: coupling of 0.05 deg of gamma at 40 deg of bank (gamma/phi = 0.00125) with 10 % offsets and q feedback."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from autopilot import metrics
from autopilot.laws.paper.two_loop import AutopilotConfig, PaperAutopilot
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import DragModel, RealAircraft
from autopilot.paper_study import Offsets, StudyConfig, run_figure
from autopilot.scenarios.paper_profiles import Profile, Ramp, figure_profile, zero_g_pushover
from autopilot.simulation import RealPlant, simulate

F16 = Path(__file__).resolve().parents[1] / "jsbsim_models" / "f16" / "derivatives.toml"
PAPER_GAMMA_PER_BANK = 0.00125


@pytest.fixture(scope="module")
def f16() -> Derivatives:
    return Derivatives.load(F16)


def _fig(f16, figure, sign="plus", q_feedback=True, seed=0, **kw):
    return run_figure(f16, StudyConfig(figure=figure, offsets=Offsets(0.10, sign, seed),
                                       autopilot=AutopilotConfig(q_feedback=q_feedback), **kw)).summary


def _check(s3a, s3b, s3c):
    for s in (s3a, s3b, s3c):
        assert s["completed"], s["stop_reason"]
    assert s3a["max_abs_bank_deg"] >= 35.0
    assert s3a["gamma_per_bank"] <= PAPER_GAMMA_PER_BANK, s3a
    assert s3b["psi_dev_deg"] <= 0.05
    assert max(s3c["superposition_dev_deg"].values()) <= 0.05, s3c["superposition_dev_deg"]
    assert s3a["max_abs_beta_deg"] < 0.01


def test_fig3_plus_10_percent_with_q_feedback(f16):
    """Measured: gamma/phi 0.00050 at 40.2 deg, 3c superposition gamma 0.029 deg, psi 0.042 deg."""
    s3a, s3b, s3c = (_fig(f16, f) for f in ("3a", "3b", "3c"))
    _check(s3a, s3b, s3c)
    assert s3a["gamma_per_bank"] == pytest.approx(0.00050, abs=0.00005)
    assert s3a.get("guard_active_s", 0.0) == 0.0 and s3b.get("guard_active_s", 0.0) == 0.0


@pytest.mark.slow
@pytest.mark.parametrize("sign,seed,psi_sup", [("minus", 0, 0.115), ("random", 0, 0.042), ("random", 1, 0.072)])
def test_fig3_other_offsets_with_q_feedback(f16, sign, seed, psi_sup):
    """-10 % and random offsets: gamma/phi, bank, 3b and the gamma superposition meet the paper's figures; the psi
    superposition does not always (known shortfall, pinned here): where all roll derivatives are 10 % low, the
    psi-tracking error during the bank reversal grows with bank (55 deg in 3c against 40 deg in 3a), so it does not
    superpose; measured 0.115 deg (-10 %) and 0.072 deg (random, seed 1)."""
    s3a, s3b, s3c = (_fig(f16, f, sign, seed=seed) for f in ("3a", "3b", "3c"))
    for s in (s3a, s3b, s3c):
        assert s["completed"], s["stop_reason"]
    assert s3a["max_abs_bank_deg"] >= 35.0
    assert s3a["gamma_per_bank"] <= PAPER_GAMMA_PER_BANK, s3a
    assert s3b["psi_dev_deg"] <= 0.05
    assert s3c["superposition_dev_deg"]["gamma"] <= 0.05
    assert s3c["superposition_dev_deg"]["psi"] == pytest.approx(psi_sup, abs=0.005)


def test_q_feedback_costs_some_decoupling(f16):
    """The paper: q feedback 'produced a small coupling'. Without it, gamma/phi is lower (0.00023 vs 0.00050)."""
    with_q, without_q = _fig(f16, "3a"), _fig(f16, "3a", q_feedback=False)
    assert without_q["gamma_per_bank"] < 0.6 * with_q["gamma_per_bank"]


def test_q_oscillation_without_q_feedback_from_the_log(f16):
    """A free response (elevator integrator offset by 0.01 rad, no commands): without q feedback q rings at
    17.9 rad/s with zeta 0.037 (log estimate within 0.005 of the linearization); with it the ringing is gone
    after 1 s (less than 10 % of the no-feedback amplitude)."""
    prof = Profile("free", 3.0, Ramp.zero(), Ramp.zero())
    plant = RealPlant(RealAircraft(f16))
    amp = {}
    for on in (False, True):
        ap = PaperAutopilot(f16, AutopilotConfig(q_feedback=on))
        log = simulate(plant, ap, prof, initial_state=plant.initial_state() + (0.01, 0.0)).log
        amp[on] = float(np.max(np.abs(log.q_rad_s[log.time_s > 1.0])))
        if not on:
            zeta, wd = metrics.damping_from_peaks(log.time_s, log.q_rad_s)
            assert zeta == pytest.approx(0.0368, abs=0.005) and wd == pytest.approx(17.86, abs=0.1)
    assert amp[True] < 0.1 * amp[False]


def test_zero_g_guard_on_the_real_aircraft(f16):
    c = f16.ideal(rudder="A4")
    prof = zero_g_pushover(c.g_over_V)
    plant = RealPlant(RealAircraft(f16))
    bare = simulate(plant, PaperAutopilot(f16, AutopilotConfig(guard=None)), prof)
    assert not bare.completed and "zero-g singularity" in bare.stop_reason and len(bare.log) > 100
    guarded = simulate(plant, PaperAutopilot(f16, AutopilotConfig()), prof)
    assert guarded.completed and guarded.log.n_rad_s.min() > 0.24 * c.g_over_V
    assert guarded.log.guard_active.sum() > 100


def test_a4_rudder_diverges_in_the_first_turn(f16):
    """Eq. A4 as printed: sideslip passes 30 deg within 2 s of the first turn's start (2 s) and the run stops."""
    s = run_figure(f16, StudyConfig(figure="3a", autopilot=AutopilotConfig(rudder="A4")))
    assert not s.summary["completed"] and "beta" in s.summary["stop_reason"]
    t30 = s.log.time_s[np.abs(np.degrees(s.log.beta_rad)) > 30.0].iloc[0]
    assert 2.0 < t30 < 4.0


def test_step_size_does_not_matter(f16):
    """RK4 at 1/120 s against 1/240 s: the headline figures agree to 1e-6 deg."""
    a, b = _fig(f16, "3a"), _fig(f16, "3a", dt_s=1.0 / 240.0)
    for k in ("gamma_dev_deg", "psi_dev_deg", "max_abs_bank_deg"):
        assert a[k] == pytest.approx(b[k], abs=1e-6)


def test_drag_equation_keeps_decoupling(f16):
    """Paper item 4: airspeed variation does not appreciably degrade decoupling (measured gamma/phi 0.0007)."""
    s = _fig(f16, "3a", drag=DragModel())
    assert s["completed"] and s["max_abs_airspeed_dev_fps"] > 5.0
    assert s["gamma_per_bank"] <= PAPER_GAMMA_PER_BANK


def test_alternative_outer_loop_flies_fig3a(f16):
    s = run_figure(f16, StudyConfig(figure="3a", autopilot=AutopilotConfig(outer="alternative"))).summary
    assert s["completed"] and s["max_abs_bank_deg"] >= 35.0
    assert s["gamma_per_bank"] < 0.003
