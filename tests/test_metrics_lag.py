"""`psi_lag_s` (metrics.command_lag_s): the track's lag behind the command, on closed-form responses; and the
numpy reference_response (a flight no longer imports scipy.signal) against scipy.signal.lsim."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from autopilot.metrics import LAG_BAND, command_lag_s, reference_response, summarize

DT = 1.0 / 120.0


def test_first_order_step_lags_tau_ln_100():
    """y' = (c - y)/tau after a step at t = 1 s: within 1 % of the step after tau ln(1/0.01) s."""
    tau = 0.7
    t = np.arange(0.0, 12.0, DT)
    c = np.where(t >= 1.0, 0.5, 0.0)
    y = np.where(t >= 1.0, 0.5 * (1.0 - np.exp(-(t - t[np.argmax(t >= 1.0)]) / tau)), 0.0)
    assert command_lag_s(t, c, y) == pytest.approx(tau * math.log(1.0 / LAG_BAND), abs=DT)


def test_ramp_lag_is_measured_from_the_end_of_the_ramp():
    """A track that is the command delayed by 2 s: settled (exactly on it) 2 s after the ramp ends."""
    t = np.arange(0.0, 40.0, DT)
    c = np.interp(t, [0.0, 5.0, 35.0], [0.0, 0.0, math.pi / 2])
    y = np.interp(t - 2.0, [0.0, 5.0, 35.0], [0.0, 0.0, math.pi / 2])
    assert command_lag_s(t, c, y) == pytest.approx(2.0 - LAG_BAND * 30.0, abs=DT)  # within 1 % of 90 deg: 0.3 s early


def test_no_step_or_not_settled_is_nan():
    t = np.arange(0.0, 10.0, DT)
    assert math.isnan(command_lag_s(t, np.zeros_like(t), np.zeros_like(t)))
    ramp = np.interp(t, [0.0, 2.0, 20.0], [0.0, 0.0, 1.0])  # still moving at the end of the log
    assert math.isnan(command_lag_s(t, ramp, ramp))
    c = np.where(t >= 1.0, 1.0, 0.0)
    assert math.isnan(command_lag_s(t, c, 0.5 * c))  # never within 1 %
    assert command_lag_s(t, c, c) == 0.0


def test_summary_reports_psi_and_gamma_lag():
    t = np.arange(0.0, 30.0, DT)
    psi_cmd = np.interp(t, [0.0, 2.0, 12.0], [0.0, 0.0, 1.0])
    log = pd.DataFrame({"time_s": t, "gamma_rad": 0.0 * t, "gamma_cmd_rad": 0.0 * t, "phi_rad": 0.0 * t,
                        "psi_cmd_rad": psi_cmd, "psi_rad": np.interp(t - 1.5, t, psi_cmd)})
    s = summarize(log)
    assert s["psi_lag_s"] == pytest.approx(1.5 - LAG_BAND * 10.0, abs=DT)
    assert math.isnan(s["gamma_lag_s"])


@pytest.mark.parametrize("coefficients", [(9.0, 54.0, 54.0), (3.0, 4.0, 2.0), (2.0, 1.0), (0.5,), (3.0, 3.0, 1.0)])
def test_reference_response_equals_scipy_lsim(coefficients):
    signal = pytest.importorskip("scipy.signal")
    rng = np.random.default_rng(3)
    t = np.arange(0.0, 30.0, DT)
    u = np.cumsum(rng.normal(size=t.size)) * 0.01
    k = list(coefficients)
    ours = reference_response(t, u, k, y0=0.2)
    _, ref, _ = signal.lsim(signal.lti([k[-1]], [1.0] + k), u - 0.2, t, interp=True)
    assert np.max(np.abs(ours - (ref + 0.2))) < 1e-10
