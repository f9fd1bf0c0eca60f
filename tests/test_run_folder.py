"""Run folders of `autopilot fly` (issue 14): a flight's name cannot put its default folder outside runs/out/, a
rerun into the same folder leaves no plot of the earlier run, and --realtime paces a real flight."""

from __future__ import annotations

import json
import time

import pytest

from autopilot.cli import main
from autopilot.files import safe_path_name
from autopilot.host import output
from autopilot.scenarios.flight_file import RUNS_DIR

LEVEL = 'aircraft = "f16"\nduration_s = {d}\n[initial]\naltitude_ft = 10000\nspeed_kcas = 400\n'


@pytest.mark.parametrize("name", ["../../../escape", "/etc/evil", "..", ".hidden", "a/../../b", "", "turn 90°"])
def test_default_run_folder_stays_under_runs_out(name):
    """Root cause: the flight file's `name` went into the path as it was (`..`, `/`)."""
    out = output.default_out_dir(name)
    assert out.parent == RUNS_DIR / "out"
    assert out.resolve().parent == (RUNS_DIR / "out").resolve()
    part = safe_path_name(name)
    assert "/" not in part and not part.startswith(".") and ".." not in part and part


@pytest.mark.slow
@pytest.mark.jsbsim
def test_rerun_with_no_plots_leaves_no_stale_png(tmp_path, capsys):
    """Root cause: a run wrote its plots only when asked and never removed the earlier run's. Decision: the run
    removes its own plot files (output.PLOT_FILES) before writing; other files in the folder are not touched."""
    f = tmp_path / "level.toml"
    f.write_text(LEVEL.format(d=0.5))
    out = tmp_path / "run"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["fly", str(f), "--out", str(out), "--quiet"]) == 0
    assert sorted(p.name for p in out.glob("*.png")) == sorted(output.PLOT_FILES)  # the names it draws
    assert main(["fly", str(f), "--out", str(out), "--quiet", "--no-plots"]) == 0
    assert list(out.glob("*.png")) == []
    assert (out / "notes.txt").read_text() == "mine" and (out / "log.parquet").is_file()
    capsys.readouterr()


@pytest.mark.slow
@pytest.mark.jsbsim
@pytest.mark.parametrize("flightgear", [False, True])
def test_realtime_flight_takes_its_simulated_time_over_the_rate_factor(tmp_path, capsys, flightgear):
    f = tmp_path / "level.toml"
    f.write_text(LEVEL.format(d=1.0) + "[output]\nflightgear_port = 55987\n")
    out = tmp_path / "rt"
    argv = ["fly", str(f), "--out", str(out), "--no-plots", "--quiet", "--realtime", "--rate-factor", "2"]
    t0 = time.perf_counter()
    assert main(argv + (["--flightgear"] if flightgear else [])) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["realtime_rate_factor"] == 2 and s["realtime_steps"] >= 120
    assert s["wall_s"] >= 0.5 * (1.0 - 1.0 / 120)  # 1 s simulated at 2x: at least 0.5 s of wall time
    assert time.perf_counter() - t0 >= 0.5
    assert s["realtime_missed_frames"] >= 0 and s["realtime_worst_lag_s"] >= 0.0
    assert "frames missed" in capsys.readouterr().err
