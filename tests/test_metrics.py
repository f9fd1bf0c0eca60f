"""Summary metrics: Eq. 31 reference responses against closed forms, summary keys, superposition, damping."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from autopilot import metrics
from autopilot.errors import UserInputError


def test_reference_response_triple_pole_step_and_ramp():
    """(s + 1)^3: coefficients (3, 3, 1). Step: 1 - e^-t (1 + t + t^2/2). Ramp: t - 3 + e^-t (3 + 2t + t^2/2)."""
    t = np.linspace(0.0, 10.0, 1201)
    step = metrics.reference_response(t, np.ones_like(t), (3.0, 3.0, 1.0))
    assert np.max(np.abs(step - (1 - np.exp(-t) * (1 + t + t ** 2 / 2)))) < 1e-9
    ramp = metrics.reference_response(t, t, (3.0, 3.0, 1.0))
    assert np.max(np.abs(ramp - (t - 3 + np.exp(-t) * (3 + 2 * t + t ** 2 / 2)))) < 1e-9
    assert metrics.reference_response(t, t, (3.0, 3.0, 1.0), y0=0.5)[0] == 0.5
    with pytest.raises(UserInputError):
        metrics.reference_response(t, t, (3.0, 0.0))


def _log(gamma, psi, phi, beta=None):
    t = np.arange(len(gamma)) * 0.5
    d = {"time_s": t, "gamma_rad": gamma, "psi_rad": psi, "phi_rad": phi,
         "gamma_cmd_rad": 0 * t, "psi_cmd_rad": 0 * t}
    if beta is not None:
        d["beta_rad"] = beta
    return pd.DataFrame(d)


def test_summary_figures():
    deg = math.radians(1.0)
    log = _log(np.array([0, 0.05, -0.02]) * deg, np.array([0, 1.0, 2.0]) * deg, np.array([0, 40, -20]) * deg,
               np.array([0, 0.001, 0]) * deg)
    s = metrics.summarize(log, gamma_ref_rad=np.zeros(3), psi_ref_rad=np.array([0, 1.0, 1.5]) * deg)
    assert s["max_abs_bank_deg"] == pytest.approx(40.0)
    assert s["gamma_dev_deg"] == pytest.approx(0.05)
    assert s["gamma_per_bank"] == pytest.approx(0.00125)
    assert s["psi_dev_deg"] == pytest.approx(0.5)
    assert s["max_abs_beta_deg"] == pytest.approx(0.001)
    assert s["completed"] is True and s["stop_reason"] == "completed"
    with pytest.raises(UserInputError, match="phi_rad"):
        metrics.summarize(log.drop(columns=["phi_rad"]))


def test_superposition_deviation_per_channel():
    deg = math.radians(1.0)
    a = _log(np.zeros(3), np.array([0, 1, 2]) * deg, np.zeros(3))
    b = _log(np.array([0, 1, 2]) * deg, np.zeros(3), np.zeros(3))
    c = _log(np.array([0, 1.01, 2]) * deg, np.array([0, 1, 1.97]) * deg, np.zeros(3))
    dev = metrics.superposition_dev_deg(c, [a, b])
    assert dev["gamma"] == pytest.approx(0.01) and dev["psi"] == pytest.approx(0.03)


def test_superposition_deviation_about_the_initial_values():
    """Runs that start at a heading / gamma y0 != 0 superpose about y0: the same logs as above offset by a constant
    (start heading 90 deg, gamma 2 deg) give the same deviations, not y0."""
    deg = math.radians(1.0)
    g0, p0 = 2.0 * deg, 90.0 * deg
    a = _log(g0 + np.zeros(3), p0 + np.array([0, 1, 2]) * deg, np.zeros(3))
    b = _log(g0 + np.array([0, 1, 2]) * deg, p0 + np.zeros(3), np.zeros(3))
    c = _log(g0 + np.array([0, 1.01, 2]) * deg, p0 + np.array([0, 1, 1.97]) * deg, np.zeros(3))
    dev = metrics.superposition_dev_deg(c, [a, b])
    assert dev["gamma"] == pytest.approx(0.01) and dev["psi"] == pytest.approx(0.03)


def test_damping_from_peaks_recovers_a_known_mode():
    zeta, wn = 0.05, 18.0
    wd = wn * math.sqrt(1 - zeta ** 2)
    t = np.arange(0, 3, 1 / 120)
    y = 0.2 + np.exp(-zeta * wn * t) * np.cos(wd * t)
    z, w = metrics.damping_from_peaks(t, y)
    assert z == pytest.approx(zeta, abs=0.003) and w == pytest.approx(wd, rel=0.01)
    with pytest.raises(UserInputError, match="peaks"):
        metrics.damping_from_peaks(t, np.exp(-t))
