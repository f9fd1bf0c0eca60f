"""``autopilot paper``: run folder contents, summary keys, exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from autopilot.cli import main

F16 = Path(__file__).resolve().parents[1] / "jsbsim_models" / "f16" / "derivatives.toml"
KEYS = {"max_abs_bank_deg", "gamma_dev_deg", "psi_dev_deg", "gamma_per_bank", "max_abs_beta_deg", "completed",
        "stop_reason"}


def test_fig3c_run_folder(tmp_path, capsys):
    out = tmp_path / "fig3c"
    rc = main(["paper", "--figure", "3c", "--duration", "14", "--derivatives", str(F16), "--out", str(out)])
    assert rc == 0
    summary = json.loads((out / "summary.json").read_text())
    assert KEYS <= set(summary) and set(summary["superposition_dev_deg"]) == {"gamma", "psi"}
    assert summary["completed"] is True and summary["design"]["a4_max_real_eigenvalue_1_s"] > 5.0
    log = pd.read_parquet(out / "log.parquet")
    assert {"time_s", "gamma_rad", "gamma_deg", "psi_ref_rad", "beta_rad", "elevator_rad", "q_deg_s"} <= set(log)
    assert all(c == "time_s" or c == "guard_active" or "_" in c for c in log.columns)
    assert log.time_s.iloc[-1] == pytest.approx(14.0)
    assert (out / "fig3c.png").stat().st_size > 10_000 and (out / "part-3a" / "log.parquet").is_file()
    config = json.loads((out / "config.json").read_text())
    assert config["figure"] == "3c" and config["offsets"] == {"fraction": 0.1, "sign": "plus", "seed": 0}
    assert "superposition_dev_deg" in capsys.readouterr().out


def test_fig2_and_a4_exit_codes(tmp_path):
    assert main(["paper", "--figure", "2", "--duration", "5", "--derivatives", str(F16),
                 "--out", str(tmp_path / "f2")]) == 0
    # A4 diverges: the run stops, keeps its log and says why; exit 1
    assert main(["paper", "--figure", "3a", "--rudder", "A4", "--derivatives", str(F16),
                 "--out", str(tmp_path / "a4")]) == 1
    s = json.loads((tmp_path / "a4" / "summary.json").read_text())
    assert s["completed"] is False and "beta" in s["stop_reason"]


@pytest.mark.parametrize("argv,msg", [
    (["--offset", "1.5"], "offset 1.5 out of range"),
    (["--derivatives", "/nonexistent.toml"], "does not exist"),
    (["--duration", "0"], "--duration"),
    (["--derivatives", str(F16.parents[1] / "737" / "derivatives.toml")], "Y_dr = 0"),
])
def test_bad_input_is_one_line_exit_2(tmp_path, capsys, argv, msg):
    rc = main(["paper", "--figure", "3a", "--out", str(tmp_path / "x")] + argv)
    err = capsys.readouterr().err
    assert rc == 2 and msg in err and err.count("\n") == 1


def test_unknown_figure_exit_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["paper", "--figure", "4"])
    assert exc.value.code == 2
