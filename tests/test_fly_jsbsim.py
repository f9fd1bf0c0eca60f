"""`autopilot fly` on JSBSim: the issue's figures on the f16 (10000 ft, 400 KCAS), divergence stops, Ctrl-C,
the CLI run folder, and a short flight against a stored log.

Each flight runs once per module (module-scoped fixtures); all of them together take a few seconds.
"""

from __future__ import annotations

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from autopilot import metrics
from autopilot.cli import main
from autopilot.host import flight, wiring
from autopilot.scenarios.flight_file import load_flight, load_scenario, parse_flight
from autopilot.testing import assert_decoupled, assert_superposes

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]

DATA = Path(__file__).parent / "data"
REF_FLIGHT = DATA / "fly_reference.toml"
REF_LOG = DATA / "fly_reference_log.csv"
REF_COLUMNS = ("time_s", "phi_rad", "p_rad_s", "q_rad_s", "r_rad_s", "alpha_rad", "beta_rad", "gamma_rad",
               "psi_rad", "vt_fps", "h_ft", "elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad",
               "throttle_cmd_norm", "elevator_rad", "aileron_rad", "rudder_rad", "det_d_rad_s")
REF_EVERY = 4
"""Every 4th row of the log is stored (30 Hz)."""
REF_ATOL = {"vt_fps": 1e-5, "h_ft": 1e-5}
REF_ATOL_DEFAULT = 1e-8


@pytest.fixture(scope="module", params=[None, "paper"], ids=["configured", "paper"])
def flights(request):
    """The flights of the f16's configured law (the direct law shaped by its margins, jsbsim_models/f16/config.toml)
    and of the paper's two loops (``inner_loop = "paper"``): both are held to the same figures. The paper's figure
    files pin the paper's law (``runs/fig3*.toml``), so the configured law flies them as ``--inner-loop direct``
    (the aircraft's table applies whenever its law flies, :mod:`autopilot.host.aircraft_law`)."""
    out = {}
    for name in ("turn90", "climb", "fig3a", "fig3b", "fig3c"):
        choice = request.param or ("direct" if name.startswith("fig3") else None)
        out[name] = wiring.fly_plan(load_scenario(name), inner_loop=choice)[0]
    left = load_scenario("turn90")
    left = replace(left, name="turn90-left", commands=tuple(replace(c, psi_deg=-c.psi_deg) for c in left.commands))
    out["turn90-left"] = wiring.fly_plan(left, inner_loop=request.param)[0]
    return out


def test_turn90(flights):
    s = flights["turn90"].summary
    assert s["completed"] and s["stop_reason"] == "completed"
    assert s["max_abs_bank_deg"] >= 30.0
    assert s["gamma_dev_deg"] <= 0.05          # issue
    assert s["altitude_dev_ft"] <= 5.0         # issue
    assert s["max_abs_beta_deg"] <= 0.3        # issue
    # measured 2026-12-13 (paper's law): bank 51.7 deg, gamma_dev 0.0009 deg, 0.03 ft, beta 0.005 deg, psi_dev
    # 0.022 deg; 2026-12-15 (configured direct law): 51.7 deg, 0.0012 deg, 0.04 ft, 0.004 deg, 0.021 deg
    assert s["gamma_dev_deg"] <= 0.005 and s["altitude_dev_ft"] <= 0.3 and s["psi_dev_deg"] <= 0.1
    assert s["gamma_per_bank"] < 0.00125 / 10  # the paper's gamma/phi is 0.00125
    assert_decoupled(flights["turn90"], gamma_per_bank=0.00125 / 10, max_beta_deg=0.3)  # the users' form


def test_turn90_left_mirrors_right(flights):
    """Regression: with the stock f16 flaperon mixing (aileron -> symmetric flap lift) every left turn diverged
    (zero-g stop at about 16 deg of bank); the project's f16 zeroes that term."""
    r, l = flights["turn90"].summary, flights["turn90-left"].summary
    assert l["completed"]
    assert l["gamma_dev_deg"] <= 0.005 and l["max_abs_beta_deg"] <= 0.05
    assert l["max_abs_bank_deg"] == pytest.approx(r["max_abs_bank_deg"], abs=0.5)


def test_climb(flights):
    s = flights["climb"].summary
    assert s["completed"]
    assert s["psi_dev_deg"] <= 0.01            # issue (measured 0.0003)
    assert s["gamma_dev_deg"] <= 0.02 and s["altitude_dev_ft"] <= 1.0
    log = flights["climb"].log
    assert log.gamma_rad.iloc[-1] == pytest.approx(np.radians(3.0), abs=np.radians(0.01))


def test_fig3c_superposition(flights):
    for n in ("fig3a", "fig3b", "fig3c"):
        assert flights[n].completed, (n, flights[n].stop_reason)
    dev = metrics.superposition_dev_deg(flights["fig3c"].log, [flights["fig3a"].log, flights["fig3b"].log])
    assert dev["gamma"] <= 0.05 and dev["psi"] <= 0.05, dev     # issue (measured 0.011, 0.024)
    assert_superposes(flights["fig3c"], [flights["fig3a"], flights["fig3b"]], gamma_deg=0.05, psi_deg=0.05)
    s = flights["fig3c"].summary
    assert s["max_abs_bank_deg"] > 30.0 and s["gamma_per_bank"] < 0.00125


def test_summary_keys_and_log_columns(flights):
    res = flights["turn90"]
    for k in ("max_abs_bank_deg", "gamma_dev_deg", "psi_dev_deg", "gamma_per_bank", "max_abs_beta_deg",
              "completed", "stop_reason", "altitude_dev_ft", "airspeed_dev_kt", "steps", "wall_s"):
        assert k in res.summary
    assert res.summary["steps"] == len(res.log) == 6001
    for c in ("time_s", "phi_rad", "p_rad_s", "q_rad_s", "r_rad_s", "alpha_rad", "alpha_dot_rad_s", "beta_rad",
              "beta_dot_rad_s", "gamma_rad", "psi_rad", "vt_fps", "h_ft", "elevator_rad", "aileron_rad",
              "rudder_rad", "throttle_cmd_norm", "det_d_rad_s", "gamma_ref_rad", "h_ref_ft"):
        assert c in res.log.columns


def _plan(text: str, name: str = "t"):
    import tomllib
    return parse_flight(tomllib.loads(text), name=name)


BASE = 'aircraft = "f16"\nduration_s = {d}\n[initial]\naltitude_ft = 10000\nspeed_kcas = 400\n'


def test_stall_stop_keeps_the_log():
    plan = _plan(BASE.format(d=20) + "[stop]\nalpha_max_deg = 1.0\n[[command]]\nt_s = 1\ngamma_deg = 10\n"
                 "rate_deg_s = 2\n")  # a pull-up of 1.8 g (5 deg/s would need 3.1 g: outside the envelope)
    res = wiring.fly_plan(plan)[0]
    assert not res.completed and res.stop_reason.startswith("stall: alpha")
    assert 1.0 < res.log.time_s.iloc[-1] < 20.0
    assert np.degrees(res.log.alpha_rad.iloc[-1]) > 1.0 and len(res.log) == res.summary["steps"]


def test_ctrl_c_writes_the_log(tmp_path):
    host = wiring.prepare(load_scenario("climb"))

    def interrupt(t_s, duration_s):
        raise KeyboardInterrupt

    res = flight.fly(host, progress=interrupt, progress_every_s=0.0)
    assert res.interrupted and not res.completed and "Ctrl-C" in res.stop_reason
    assert 0 < len(res.log) < 3601
    from autopilot.host.output import write_flight
    out = write_flight(res, tmp_path / "run", plots_on=False)
    assert json.loads((out / "summary.json").read_text())["completed"] is False
    assert len(pd.read_parquet(out / "log.parquet")) == len(res.log)


def test_cli_run_folder(tmp_path, capsys):
    rc = main(["fly", "--aircraft", "f16", "--scenario", "climb", "--duration", "6", "--out", str(tmp_path / "r"),
               "--quiet"])
    out = capsys.readouterr().out
    assert rc == 0 and "gamma_dev_deg" in out
    folder = tmp_path / "r"
    for f in ("log.parquet", "summary.json", "flight.toml", "fig3-layout.png", "deviation.png", "flight.png"):
        assert (folder / f).is_file(), f
    assert load_flight(folder / "flight.toml").duration_s == 6.0
    log = pd.read_parquet(folder / "log.parquet")
    assert log.columns[0] == "time_s" and "gamma_deg" in log.columns
    assert not any(p.name.startswith(".") for p in folder.iterdir())  # no stream or partial file left


def _reference_log() -> pd.DataFrame:
    res = wiring.fly_plan(load_flight(REF_FLIGHT))[0]
    assert res.completed
    return res.log.loc[::REF_EVERY, list(REF_COLUMNS)].reset_index(drop=True)


def test_reference_log():
    """The short reference flight, column by column against tests/data/fly_reference_log.csv."""
    new = _reference_log()
    old = pd.read_csv(REF_LOG)
    assert list(old.columns) == list(REF_COLUMNS) and len(old) == len(new)
    worst = []
    for c in REF_COLUMNS:
        d = np.abs(new[c].to_numpy() - old[c].to_numpy())
        i = int(np.argmax(d))
        worst.append((d[i] / REF_ATOL.get(c, REF_ATOL_DEFAULT), c, d[i], float(old.time_s[i])))
    worst.sort(reverse=True)
    bad = [w for w in worst if w[0] > 1.0]
    report = "; ".join(f"{c}: |diff| {d:.3g} at t = {t:.3f} s (tol {REF_ATOL.get(c, REF_ATOL_DEFAULT):g})"
                       for _r, c, d, t in worst[:5])
    assert not bad, "worst differences from the stored log: " + report


if __name__ == "__main__" and "--regenerate" in sys.argv:
    _reference_log().to_csv(REF_LOG, index=False, float_format="%.12g")
    print(f"wrote {REF_LOG}")


def test_identified_at_the_initial_condition():
    """Off the stored point (10000 ft / 400 KCAS) the derivatives are identified at the flight's own trim.
    Measured: 20000 ft / 450 KCAS turn90 at 58 deg of bank, gamma_dev 0.0012 deg, 0.04 ft."""
    plan = replace(load_scenario("turn90"), altitude_ft=20000.0, speed_kcas=450.0)
    res, host = wiring.fly_plan(plan)
    assert host.derivatives_source.startswith("identified at 20000 ft, 450 KCAS")
    s = res.summary
    assert s["completed"] and s["max_abs_bank_deg"] > 50.0
    assert s["gamma_dev_deg"] <= 0.01 and s["altitude_dev_ft"] <= 0.5 and s["max_abs_beta_deg"] <= 0.05


def test_flightgear_output_directive(tmp_path):
    """--flightgear writes JSBSim's FLIGHTGEAR output directive and the flight runs with output on (UDP to a
    port nobody listens on is harmless)."""
    host = wiring.prepare(load_scenario("climb").with_duration(1.0))
    path = host.fdm.stream_flightgear(port=55991, rate_hz=30.0)
    assert 'type="FLIGHTGEAR"' in path.read_text() and 'port="55991"' in path.read_text()
    assert flight.fly(host).completed


def test_controller_every_two_fdm_steps():
    """The law at 120 Hz over JSBSim at 240 Hz (controller_every = 2) flies turn90 to the same figures
    (measured: gamma_dev 0.0010 deg, 0.04 ft). A 60 Hz law over 120 Hz: the f16's configured law (the direct law,
    all-loop delay margin 0.110 s) and the paper's two loops with their default inner tracking (5 1/s, elevator-loop
    delay margin 0.038 s, `autopilot margins`) fly to the same figures (measured 0.0009 deg, 0.03 ft); the paper's
    with the former 20 1/s (delay margin 0.019 s, about one 60-Hz frame) diverges."""
    base = load_scenario("turn90")
    fine = wiring.fly_plan(replace(base, dt_s=1.0 / 240.0, controller_every=2))[0].summary
    assert fine["completed"] and fine["controller_dt_s"] == pytest.approx(1.0 / 120.0)
    assert fine["fdm_steps"] == 12001 and fine["steps"] == 6001
    assert fine["gamma_dev_deg"] <= 0.005 and fine["altitude_dev_ft"] <= 0.3
    coarse_plan = replace(base, controller_every=2)
    coarse = wiring.fly_plan(coarse_plan)[0]
    assert coarse.completed and coarse.summary["gamma_dev_deg"] <= 0.005
    paper = wiring.fly_plan(coarse_plan, inner_loop="paper")[0]
    assert paper.completed and paper.summary["gamma_dev_deg"] <= 0.005
    stiff = wiring.fly_plan(coarse_plan, wiring.host_config(coarse_plan, inner_tracking_1_s=20.0),
                            inner_loop="paper")[0]
    assert not stiff.completed
