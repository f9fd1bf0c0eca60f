"""``autopilot.testing``: the assertions on synthetic logs (their failure messages print the figures and the worst
moment), and the pytest plugin as a user gets it: a test folder of their own with no conftest, run by pytest in a
subprocess (the fixtures come through the ``pytest11`` entry point)."""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pandas as pd
import pytest

from autopilot.testing import FlightRecord, assert_decoupled, assert_held, assert_superposes


def _log(gamma_err_deg=0.0, at_s=2.0, bank_deg=30.0, n=401, dt=0.01):
    t = np.arange(n) * dt
    err = np.where(np.isclose(t, at_s), math.radians(gamma_err_deg), 0.0)
    return pd.DataFrame({
        "time_s": t, "gamma_rad": err, "gamma_ref_rad": 0.0 * t, "psi_rad": 0.01 * t, "psi_ref_rad": 0.01 * t,
        "phi_rad": np.full(n, math.radians(bank_deg)), "beta_rad": 0.0 * t, "h_ft": 1000.0 + 0 * t,
        "h_ref_ft": 1000.0 + 0 * t})


def test_assert_decoupled_reports_figures_and_worst_moment():
    ok = FlightRecord(_log(0.03), {}, True, "completed", "ok")
    assert_decoupled(ok, gamma_per_bank=0.002)  # 0.03 / 30 = 0.001
    bad = FlightRecord(_log(0.09), {}, True, "completed", "bad")
    with pytest.raises(AssertionError) as exc:
        assert_decoupled(bad, gamma_per_bank=0.002)
    msg = str(exc.value)
    assert "gamma/bank = 0.003 > 0.002" in msg and "worst moment: t = 2.00 s" in msg and "phi 30.0000 deg" in msg


def test_assert_held_and_stopped_flight():
    r = FlightRecord(_log(0.2, at_s=3.0), {}, True, "completed", "f")
    assert_held(r, psi_deg=1e-9, altitude_ft=0.1)
    with pytest.raises(AssertionError, match=r"max \|gamma - gamma_ref\| = 0.2 deg > 0.1 deg; worst moment: t = 3.00"):
        assert_held(r, gamma_deg=0.1)
    stopped = FlightRecord(_log(), {}, False, "stall: alpha 26 deg > 25 deg at t = 3.1 s", "s")
    with pytest.raises(AssertionError, match="did not complete: stall"):
        assert_held(stopped, gamma_deg=1.0)


def test_assert_superposes():
    a, b = _log(), _log()
    c = _log()
    c["psi_rad"] = a.psi_rad + b.psi_rad - a.psi_rad.iloc[0]
    rec = [FlightRecord(x, {}, True, "completed", n) for x, n in ((c, "c"), (a, "a"), (b, "b"))]
    assert_superposes(rec[0], rec[1:], gamma_deg=1e-9, psi_deg=1e-9)
    c.loc[100, "gamma_rad"] = math.radians(0.07)
    with pytest.raises(AssertionError, match=r"gamma: max \|combined - sum of parts\| = 0.0700 deg > 0.05 deg at t = 1.00"):
        assert_superposes(rec[0], rec[1:])


USER_TEST = '''
import math
import jsbsim
from autopilot.testing import assert_decoupled, assert_bumpless


def _my_fdm():
    fdm = jsbsim.FGFDMExec(jsbsim.get_default_root_dir())
    fdm.set_debug_level(0)
    fdm.load_model("c172p")
    fdm["ic/h-sl-ft"] = 3000
    fdm["ic/vc-kts"] = 100
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    fdm.do_trim(1)
    return fdm


def _turn(autopilot_session):
    fdm = _my_fdm()
    ap = autopilot_session(fdm)
    assert ap.engage(), ap.status_reason
    ap.command(psi_deg=60, rate_deg_s=5)
    for _ in range(20 * 120):
        ap.run()
    return ap


def test_my_c172_turn_is_decoupled(autopilot_session, session_result):
    result = session_result(_turn(autopilot_session))
    assert_decoupled(result, gamma_per_bank=0.002, max_beta_deg=0.5)
    assert_bumpless(result)


def test_too_strict_fails_with_figures(autopilot_session):
    assert_decoupled(_turn(autopilot_session), gamma_per_bank=1e-7)
'''


@pytest.mark.jsbsim
@pytest.mark.slow
def test_plugin_in_a_users_test_folder(tmp_path):
    (tmp_path / "test_user.py").write_text(textwrap.dedent(USER_TEST))
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 1, out
    assert "1 failed, 1 passed" in out, out
    assert "gamma/bank =" in out and "> 1e-07" in out and "worst moment: t =" in out, out
    assert "fixture 'autopilot_session' not found" not in out
