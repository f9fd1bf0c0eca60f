"""``autopilot compare`` on the c172x 90-deg turn: this autopilot against the classical baseline and JSBSim's own
c172x autopilot, on the same airframe and reference; the stock driver; CLI files and exit codes."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from autopilot.cli import main
from autopilot.errors import UserInputError

ROOT = Path(__file__).resolve().parents[1]
TURN = ROOT / "runs" / "compare" / "c172x_turn90.toml"

pytestmark = pytest.mark.jsbsim


@pytest.fixture(scope="module")
def bare_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmp")
    assert main(["compare", str(TURN), "--out", str(out)]) == 0
    rows = json.loads((out / "compare.json").read_text())
    return out, {r["autopilot"]: r for r in rows}


def test_compare_c172x_turn90_bare(bare_rows):
    """The issue's claims: our altitude deviation at least 20x below the stock autopilot's and below the classical
    baseline's, plus loose sanity bounds (ours inside the issue's 3 ft target, every row flew the turn without
    losing 200 ft). Measured (bare c172x, 100 KCAS, 4000 ft, 5.9 deg/s): altitude deviation 0.015 ft (decoupling,
    direct law), 4.66 ft (classical), 25.7 ft (stock c172ap); bank 29.7 / 38.5 / 30.0 deg."""
    out, rows = bare_rows
    assert list(rows) == ["decoupling", "classical", "stock"]
    a, b, c = rows["decoupling"], rows["classical"], rows["stock"]
    assert all(r["completed"] and r["variant"] == "bare" for r in rows.values())
    assert a["law"] == "direct"  # tail-aft: the host's selection takes the direct law
    assert a["altitude_dev_ft"] * 20 <= c["altitude_dev_ft"]          # the issue: >= 20x below stock
    assert a["altitude_dev_ft"] < b["altitude_dev_ft"]                 # and below the classical baseline
    assert a["altitude_dev_ft"] <= 3.0                                  # the altitude target
    assert all(0.0 <= r["altitude_dev_ft"] < 200.0 for r in rows.values())
    assert c["max_abs_bank_deg"] == pytest.approx(30.0, abs=1.0)  # the stock heading error clip: 30 deg of bank
    for f in ("compare.png", "compare.csv", "log_stock.parquet", "flight.toml"):
        assert (out / f).stat().st_size > 100


def test_compare_c172x_turn90_original_variant(tmp_path):
    """The stock FCS for every row (actuator lag, bias, hysteresis): the same ordering claims and sanity bounds as
    the bare airframe. Measured: 0.196 ft (decoupling), 8.84 ft (classical), 55.0 ft (stock); the stock
    autopilot's 55 ft is close to the 57-67 ft known for it in a 30-deg-bank 90-deg turn."""
    from autopilot.compare import compare
    from autopilot.scenarios.flight_file import load_flight

    res = compare(load_flight(TURN), variant="original")
    rows = {r["autopilot"]: r for r in res.rows}
    assert all(r["completed"] for r in rows.values())
    a, b, c = (rows[k]["altitude_dev_ft"] for k in ("decoupling", "classical", "stock"))
    assert a * 20 <= c and a < b
    assert a <= 3.0 and all(0.0 <= v < 200.0 for v in (a, b, c))


def test_stock_autopilot_refused_where_none_ships(tmp_path):
    from autopilot.host import stock_autopilot
    from autopilot.scenarios.flight_file import load_flight

    plan = load_flight(ROOT / "runs" / "compare" / "c172p_turn90.toml")
    with pytest.raises(UserInputError, match="ships no stock autopilot driven here; allowed: c172x"):
        stock_autopilot.prepare(plan)
    from autopilot.compare import compare

    res = compare(plan.with_duration(8.0), ("decoupling", "stock"))
    assert [r["autopilot"] for r in res.rows] == ["decoupling"] and "stock" in res.skipped


def test_compare_cli_bad_input(tmp_path, capsys):
    assert main(["compare", str(TURN), "--out", str(tmp_path), "--autopilots", "decoupling,pid"]) == 2
    assert "'pid' unknown; allowed: decoupling, classical, stock" in capsys.readouterr().err
    assert main(["compare", str(tmp_path / "nope.toml"), "--out", str(tmp_path)]) == 2


def test_overlay_plots_log_columns_only(tmp_path, bare_rows):
    """Plotting computes nothing: the altitude panel is the data side's ``h_dev_ft`` column (added by compare), so
    the plot needs no ``h_ft``/``h_ref_ft``."""
    import numpy as np
    import pandas as pd

    from autopilot.compare.plots import PANELS, plot_overlay

    out, _rows = bare_rows
    log = pd.read_parquet(out / "log_decoupling.parquet")
    assert np.allclose(log.h_dev_ft, log.h_ft - log.h_ref_ft, rtol=0, atol=1e-9)
    cols = ["time_s", "psi_cmd_rad"] + [c for c, _, _ in PANELS]
    path = plot_overlay({"a": log[cols]}, tmp_path / "o.png", "t")
    assert path.stat().st_size > 1000
