"""User errors of ``autopilot campaign`` and ``autopilot compare``: one line on stderr and exit code 2, before
anything is flown (no traceback, no empty table with exit 0, no campaign of failed flights)."""

from __future__ import annotations

from pathlib import Path

import pytest

from autopilot.cli import main

ROOT = Path(__file__).resolve().parents[1]
C172P_TURN = str(ROOT / "runs" / "compare" / "c172p_turn90.toml")


def _campaign(tmp_path: Path, flight: str = C172P_TURN) -> Path:
    p = tmp_path / "c.toml"
    p.write_text(f'flights = ["{flight}"]\nn_per_flight = 2\nseed = 1\nduration_s = 5\n')
    return p


def _one_line_exit_2(capsys, argv, *words):
    rc = main(argv)
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert rc == 2, (rc, cap.out, err)
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, err
    return err


@pytest.mark.parametrize("address", ["bad:address", "tcp://host", "tcp://host:port", "ftp://host:8786",
                                     "tcp://host:99999", ""])
def test_campaign_bad_scheduler_address(tmp_path, capsys, address):
    _one_line_exit_2(capsys, ["campaign", str(_campaign(tmp_path)), "--out", str(tmp_path / "o"),
                              "--backend", "dask", "--scheduler", address, "--no-progress"],
                     "--scheduler", "tcp://")
    assert not (tmp_path / "o" / "results.jsonl").exists()


def test_campaign_scheduler_address_forms():
    from autopilot.cli.campaign import check_scheduler_address

    for ok in ("tcp://127.0.0.1:8786", "tls://sched.example.org:8786", "127.0.0.1:8786", "tcp://[::1]:8786",
               "inproc://10.0.0.1/1234/1", "ws://h:80"):
        check_scheduler_address(ok)


@pytest.mark.parametrize("limit", ["-1", "0"])
def test_campaign_limit_at_least_one(tmp_path, capsys, limit):
    _one_line_exit_2(capsys, ["campaign", str(_campaign(tmp_path)), "--out", str(tmp_path / "o"), "--limit", limit,
                              "--no-progress"], "--limit", limit)


def test_campaign_unknown_aircraft_in_a_flight_file(tmp_path, capsys):
    f = tmp_path / "nope.toml"
    f.write_text(Path(C172P_TURN).read_text().replace('aircraft = "c172p"', 'aircraft = "nope"'))
    assert 'aircraft = "nope"' in f.read_text()
    _one_line_exit_2(capsys, ["campaign", str(_campaign(tmp_path, str(f))), "--out", str(tmp_path / "o"),
                              "--workers", "1", "--no-progress"], "nope", str(f.name))
    assert not (tmp_path / "o" / "results.jsonl").exists()


@pytest.mark.parametrize("value", ["", " , ", ","])
def test_compare_empty_autopilot_list(tmp_path, capsys, value):
    _one_line_exit_2(capsys, ["compare", C172P_TURN, "--out", str(tmp_path / "o"), "--autopilots", value],
                     "--autopilots", "decoupling", "classical", "stock")


def test_compare_stock_on_an_aircraft_without_one(tmp_path, capsys):
    err = _one_line_exit_2(capsys, ["compare", str(ROOT / "runs" / "turn90.toml"), "--out", str(tmp_path / "o"),
                                    "--autopilots", "stock"], "nothing to fly", "stock", "f16")
    assert not (tmp_path / "o" / "compare.json").exists(), err
