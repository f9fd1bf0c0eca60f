"""Campaigns: file validation, seeded draws, the sensor chain, and small campaigns on JSBSim (parallel workers,
a killed worker, --resume, failures recorded with their reason, the Dask backend)."""

from __future__ import annotations

import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from autopilot.campaign import perturbations as pert
from autopilot.campaign.runner import read_results, run_campaign
from autopilot.campaign.sensors import SensedLaw
from autopilot.campaign.spec import load_campaign, parse_campaign
from autopilot.errors import UserInputError
from fakes import EchoLaw

ROOT = Path(__file__).resolve().parents[1]
C172P_TURN = str(ROOT / "runs" / "compare" / "c172p_turn90.toml")


def _spec(tmp_path: Path, n: int = 6, flights=None, **pt) -> Path:
    import tomli_w

    p = tmp_path / "c.toml"
    p.write_text(tomli_w.dumps({"flights": flights or [C172P_TURN], "n_per_flight": n, "seed": 11,
                                "duration_s": 12, "perturbations": pt}))
    return p


# ------------------------------------------------------------------------------------------------ pure parts
def test_campaign_file_errors_name_the_key(tmp_path):
    with pytest.raises(UserInputError, match="unknown key 'n'; allowed: name"):
        parse_campaign({"flights": [C172P_TURN], "n": 3})
    with pytest.raises(UserInputError, match="turbulence = 'strong'; allowed: none, light, moderate, severe"):
        parse_campaign({"flights": [C172P_TURN], "perturbations": {"turbulence": "strong"}})
    with pytest.raises(UserInputError, match="derivative_error = 2"):
        parse_campaign({"flights": [C172P_TURN], "perturbations": {"derivative_error": 2}})
    with pytest.raises(UserInputError, match="flight file 'nope.toml' does not exist"):
        parse_campaign({"flights": ["nope.toml"]}, source=str(tmp_path / "c.toml"))
    with pytest.raises(UserInputError, match="autopilot = 'pid'; allowed: decoupling, incremental, classical, stock"):
        parse_campaign({"flights": [C172P_TURN], "autopilot": "pid"})
    spec = load_campaign(ROOT / "runs" / "campaigns" / "robust_turn90.toml")
    assert spec.n_flights == 200 and spec.perturbations.turbulence == "moderate"


def test_draws_are_seeded_per_index_and_within_bounds(tmp_path):
    spec = load_campaign(_spec(tmp_path, n=50, derivative_error=0.1, wind_kt=10,
                               initial={"altitude_ft": 100, "heading_deg": 5}))
    a, b = pert.draw(spec, 17), pert.draw(spec, 17)
    assert a == b  # same index, same draw, whatever the order
    assert pert.draw(spec, 18).derivative_factors != a.derivative_factors
    f = np.array([list(pert.draw(spec, i).derivative_factors.values()) for i in range(50)])
    assert f.shape == (50, len(pert.SCALED_DERIVATIVES))
    assert f.min() >= 0.9 and f.max() <= 1.1
    assert abs(f.mean() - 1.0) < 0.01  # 1250 U(0.9, 1.1) draws: sd of the mean 0.0016
    assert "V0_fps" not in a.derivative_factors and "Z_de" in a.derivative_factors
    assert 0 <= a.wind_speed_kt <= 10 and abs(a.d_altitude_ft) <= 100 and abs(a.d_heading_deg) <= 5




def test_sensor_chain_delay_and_noise_level():
    law = SensedLaw(EchoLaw(), {}, 1, delay_s=0.025, dt_s=1 / 120)
    assert law.delay_frames == 3
    outs = [law.step((float(k),) + (0.0,) * 11, (0.0,), 0.0, 0.0)[0][0] for k in range(8)]
    assert outs == [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0]  # starts settled at the first value, 3 frames late
    law = SensedLaw(EchoLaw(), {"angles_deg": 0.5, "h_ft": 2.0}, 5, 0.0, 1 / 120)
    m = np.array([law.measure((0.0,) * 12) for _ in range(4000)])
    assert np.degrees(m[:, 0].std()) == pytest.approx(0.5, rel=0.05)
    assert m[:, 11].std() == pytest.approx(2.0, rel=0.05)
    assert np.all(m[:, 1] == 0.0)  # no rate noise asked for


def test_sensed_law_reads_through_to_the_wrapped_law():
    """The sensors are transparent to the host: a baseline that lags the Eq. 31 reference by design
    (``follows_reference = False``) keeps saying so behind them, so the loss-of-control monitor spares it the
    tracking stops (before: every classical c172p flight of a moderate campaign stopped as "lost track")."""
    from autopilot.host.monitor import LossOfControlMonitor

    class Lagging(EchoLaw):
        follows_reference = False

    law = SensedLaw(Lagging(), {"angles_deg": 0.1}, 1, delay_s=0.01, dt_s=1 / 120)
    assert law.follows_reference is False
    cmds = [0.0] * 240
    assert LossOfControlMonitor(law, (), 1 / 120, cmds, cmds, 200.0).tracking is False


def test_torn_last_line_is_ignored(tmp_path):
    p = tmp_path / "results.jsonl"
    p.write_text('{"index": 0, "status": "completed"}\n{"index": 1, "stat')
    assert list(read_results(p)) == [0]


# ------------------------------------------------------------------------------------------------ on JSBSim
class _NoFlights:
    """A spec whose worker is never asked to fly (the worker process only waits on its pipe)."""

    def fly_job(self, index):  # pragma: no cover - not reached
        return {"index": index, "status": "completed", "reason": "completed"}


def test_a_flight_handed_to_a_killed_worker_is_lost_not_a_crash():
    """The race of the killed-worker test below: a worker SIGKILLed between its result and the next flight's
    hand-over. The hand-over raised BrokenPipeError out of the campaign (seen once in a full suite run); now the
    worker keeps the index, and the loop finds it dead through its sentinel and records that flight as lost."""
    import multiprocessing as mp

    from autopilot.campaign.backends import _died_row, _Worker

    w = _Worker(mp.get_context("fork"), _NoFlights())
    os.kill(w.proc.pid, signal.SIGKILL)
    w.proc.join(timeout=5)
    w.send(3)
    assert w.index == 3
    row = _died_row(w.index, w.proc.exitcode, w.proc.pid)
    assert row["status"] == "lost" and row["index"] == 3


@pytest.mark.jsbsim
def test_killed_worker_loses_only_its_flight_and_resume_flies_only_the_missing(tmp_path):
    """8 c172p flights on 2 workers; one worker is SIGKILLed after the first result. Measured: 7 completed + 1 lost,
    then --resume flies exactly that one; the 7 earlier rows are unchanged."""
    spec = load_campaign(_spec(tmp_path, n=8, derivative_error=0.1))
    out = tmp_path / "run"
    killed = []

    def killer(pids):
        def go():
            path = out / "results.jsonl"
            t0 = time.time()
            while time.time() - t0 < 60:
                if path.is_file() and path.read_text().count("\n") >= 1:
                    os.kill(pids[0], signal.SIGKILL)
                    killed.append(pids[0])
                    return
                time.sleep(0.02)

        threading.Thread(target=go, daemon=True).start()

    res = run_campaign(spec, out, workers=2, progress=False, on_start=killer)
    assert killed
    rep = res.report
    assert rep["completed"] + rep["lost"] == 8 and rep["lost"] == 1, rep
    assert rep["missing"] == 1
    before = read_results(out / "results.jsonl")
    lost = [i for i, r in before.items() if r["status"] == "lost"]
    assert len(lost) == 1 and "SIGKILL" in before[lost[0]]["reason"]
    with pytest.raises(UserInputError, match="--resume"):
        run_campaign(spec, out, workers=2, progress=False)
    res2 = run_campaign(spec, out, workers=2, progress=False, resume=True)
    assert res2.flown_now == 1
    assert res2.report["completed"] == 8 and res2.report["missing"] == 0
    after = read_results(out / "results.jsonl")
    for i, r in before.items():
        if r["status"] == "completed":
            assert after[i] == r
    assert after[lost[0]]["status"] == "completed"
    # a flight's result does not depend on the worker or the order: the lost one, re-flown, matches an in-process run
    from autopilot.campaign.flights import fly_job

    again = fly_job(spec, lost[0])
    assert again["altitude_dev_ft"] == pytest.approx(after[lost[0]]["altitude_dev_ft"], rel=1e-6, abs=1e-9)
    import pandas as pd

    # flights.parquet where pyarrow is installed (the parquet extra), flights.csv otherwise
    parquet = out / "flights.parquet"
    table = pd.read_parquet(parquet) if parquet.is_file() else pd.read_csv(out / "flights.csv")
    assert len(table) == 8 and "gamma_per_bank" in table.columns
    assert (out / "histograms.png").stat().st_size > 10000
    report = json.loads((out / "campaign.json").read_text())
    assert report["groups"]["c172p"]["fraction_gamma_per_bank_ok"] == 1.0


@pytest.mark.jsbsim
def test_interrupted_campaign_resumes_and_failures_carry_reasons(tmp_path):
    """A flight that cannot trim (c172p at 140 KCAS) and one stopped by the host (altitude limit above the flight)
    are recorded with their reasons; a campaign stopped after 2 flights (--limit) flies only the other 2 on
    --resume."""
    bad_trim = tmp_path / "fast.toml"
    bad_trim.write_text((ROOT / "runs" / "compare" / "c172p_turn90.toml").read_text()
                        .replace("speed_kcas = 100", "speed_kcas = 140"))
    low = tmp_path / "low.toml"
    low.write_text((ROOT / "runs" / "compare" / "c172p_turn90.toml").read_text()
                   + "\n[stop]\nmin_altitude_agl_ft = 4100.0\n")
    spec = load_campaign(_spec(tmp_path, n=2, flights=[str(bad_trim), str(low)]))
    out = tmp_path / "run"
    r1 = run_campaign(spec, out, workers=1, progress=False, limit=2)
    assert r1.flown_now == 2 and r1.report["missing"] == 2
    r2 = run_campaign(spec, out, workers=2, progress=False, resume=True)
    assert r2.flown_now == 2
    rows = read_results(out / "results.jsonl")
    assert all(r["status"] == "failed" for r in rows.values())
    assert rows[0]["reason"].startswith("error: TrimError: JSBSim full trim failed")
    assert rows[2]["reason"].startswith("diverged: ground contact: altitude 4")
    reasons = r2.report["failure_reasons"]
    assert reasons.get("error: TrimError") == 2 and reasons.get("diverged: ground contact") == 2, reasons


@pytest.mark.jsbsim
def test_dask_local_cluster_backend(tmp_path):
    """Dask LocalCluster gives the local backend's figures. Regression: a reused FDM (here forked from this test
    process, which flew earlier tests) burnt its earlier flights' fuel and changed the results by 1e-4 relative;
    the worker now refills the tanks before each flight."""
    pytest.importorskip("distributed")
    spec = load_campaign(_spec(tmp_path, n=2, derivative_error=0.1))
    res = run_campaign(spec, tmp_path / "run", workers=1, backend="dask", progress=False)
    assert res.report["completed"] == 2
    local = run_campaign(spec, tmp_path / "run_local", workers=1, progress=False)
    for i in range(2):
        assert res.table.altitude_dev_ft[i] == pytest.approx(local.table.altitude_dev_ft[i], rel=1e-6)


def test_dask_missing_says_how_to_install(monkeypatch):
    import builtins

    from autopilot.campaign import backends

    real = builtins.__import__

    def fake(name, *a, **k):
        if name == "distributed":
            raise ImportError(name)
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(UserInputError, match=r'pip install "dask\[distributed\]"'):
        backends.import_distributed()


@pytest.mark.jsbsim
def test_campaign_cli_exit_codes_and_table(tmp_path, capsys):
    from autopilot.cli import main

    spec = _spec(tmp_path, n=2, derivative_error=0.1)
    out = tmp_path / "run"
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "1", "--limit", "1", "--no-progress"]) == 1
    assert "1 missing" in capsys.readouterr().out
    assert main(["campaign", str(spec), "--out", str(out), "--resume", "--no-progress"]) == 0
    text = capsys.readouterr().out
    assert "2 completed, 0 failed, 0 lost, 0 missing" in text and "(1 flown now)" in text
    assert main(["campaign", str(tmp_path / "nope.toml"), "--out", str(out)]) == 2
    assert main(["campaign", str(spec), "--out", str(out), "--workers", "0"]) == 2


def test_heading_spread_keeps_the_turn_a_90_deg_right_turn():
    """Regression (review finding): a negative heading draw was wrapped to 359.x deg while the psi command was not,
    so the flight turned 270 deg the wrong way."""
    from autopilot.campaign.flights import offset_initial_condition
    from autopilot.campaign.perturbations import Draw
    from autopilot.scenarios.flight_file import load_flight

    plan = load_flight(Path(__file__).resolve().parents[1] / "runs" / "turn90.toml")
    for dh in (-3.7, 2.2):
        p = offset_initial_condition(plan, Draw(index=0, flight_index=0, d_heading_deg=dh))
        final = [c.psi_deg for c in p.commands if c.psi_deg is not None][-1]
        assert final - p.heading_deg == pytest.approx(90.0)
        assert p.heading_deg == pytest.approx(plan.heading_deg + dh)
