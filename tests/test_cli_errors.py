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
    try:
        rc = main(argv)
    except SystemExit as exc:  # argparse's own errors (one line too: autopilot.cli._Parser)
        rc = exc.code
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


# ------------------------------------------------------------------------------------------------ audit (hygiene)
# Every option the last two sessions added, each bad value: one line on stderr, exit 2, before anything is flown or
# written (`autopilot margins` options, campaign --gust-axes and the gust_axes / twins / autopilots keys,
# $AUTOPILOT_COMPILED in every command that flies, compare's --seed / --draw).
@pytest.mark.parametrize("argv, words", [
    (["--grid", "3x"], ("--grid '3x'", "NxM")),
    (["--grid", "21"], ("--grid '21'", "<= 20")),
    (["--altitude-ft", "nan"], ("--altitude-ft 'nan'",)),
    (["--altitude-ft", "1000:0:100"], ("--altitude-ft '1000:0:100'", "step > 0")),
    (["--altitude-ft", "200000"], ("--altitude-ft 200000", "[-1000, 100000]")),
    (["--speed-kcas", "-5"], ("--speed-kcas -5", "[1, 2000]")),
    (["--inner-loop", "bogus"], ("--inner-loop", "'bogus'", "auto")),
    (["--out", ""], ("--out", "empty", "folder path")),
])
def test_margins_bad_options(tmp_path, capsys, argv, words):
    _one_line_exit_2(capsys, ["margins", "--aircraft", "f16", "--no-plots", *argv], *words)


@pytest.mark.parametrize("argv, words", [
    (["--aircraft", ","], ("--aircraft ','", "names no aircraft")),
    (["--fleet", "--aircraft", ","], ("--aircraft ','", "names no aircraft")),  # was an IndexError traceback
    (["--aircraft", "A320"], ("'A320'", "no reference condition", "--altitude-ft")),
    ([str(C172P_TURN), "--aircraft", "f16"], ("either a flight file or --aircraft",)),
])
def test_margins_bad_aircraft_selection(capsys, argv, words):
    _one_line_exit_2(capsys, ["margins", "--no-plots", *argv], *words)


def test_margins_empty_out_writes_nothing_in_the_current_folder(tmp_path, capsys, monkeypatch):
    """``--out ''`` (an unset shell variable) meant the current folder: margins.json was written there, exit 0."""
    monkeypatch.chdir(tmp_path)
    _one_line_exit_2(capsys, ["margins", "--aircraft", "f16", "--out", ""], "empty")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("table, words", [
    ('twins = "yes"', ("twins = 'yes'", "true or false")),
    ("twins = 1", ("twins = 1", "true or false")),
    ('autopilots = "decoupling"', ("autopilots = 'decoupling'", "a list of distinct names")),
    ("autopilots = []", ("autopilots = []", "a list of distinct names")),
    ('autopilots = ["decoupling", "decoupling"]', ("autopilots = ['decoupling', 'decoupling']", "distinct")),
    ('autopilots = ["x"]', ("autopilots = ['x']", "decoupling", "classical")),
    ("autopilots = [1]", ("autopilots = [1]",)),
    ('autopilots = [["decoupling"]]', ("autopilots = [['decoupling']]",)),
    ('autopilot = "decoupling"\nautopilots = ["classical"]', ("autopilot = 'decoupling' and autopilots", "one of")),
    ('[perturbations]\nturbulence = "moderate"\nturbulence_source = "host"\ngust_axes = ["body"]',
     ("gust_axes = ['body']", "ned, path, body")),
])
def test_campaign_bad_keys(tmp_path, capsys, table, words):
    c = _campaign(tmp_path)
    c.write_text(c.read_text() + table + "\n")
    _one_line_exit_2(capsys, ["campaign", str(c), "--out", str(tmp_path / "o"), "--no-progress"], *words)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["", "   "])
def test_campaign_empty_gust_axes(tmp_path, capsys, value):
    _one_line_exit_2(capsys, ["campaign", str(_campaign(tmp_path)), "--out", str(tmp_path / "o"), "--gust-axes",
                              value], "--gust-axes", "ned, path, body")


@pytest.mark.parametrize("command", ["campaign", "fleet"])
def test_bad_autopilot_compiled_stops_before_a_run_of_failed_flights(tmp_path, capsys, monkeypatch, command):
    """Was exit 0 with every flight 'failed' in results.jsonl (the check ran in each worker's flight)."""
    monkeypatch.setenv("AUTOPILOT_COMPILED", "maybe")
    out = tmp_path / "o"
    argv = (["campaign", str(_campaign(tmp_path)), "--workers", "1"] if command == "campaign"
            else ["fleet", "--aircraft", "c172r", "--workers", "1"])
    _one_line_exit_2(capsys, [*argv, "--out", str(out), "--no-progress"], "AUTOPILOT_COMPILED='maybe'", "1/0")
    assert not (out / "results.jsonl").exists()


@pytest.mark.parametrize("flag", ["--seed", "--draw"])
def test_compare_draw_flags_need_perturbations(tmp_path, capsys, flag):
    """Were silently ignored without --perturbations (a calm-air compare that looked like a draw's)."""
    _one_line_exit_2(capsys, ["compare", C172P_TURN, "--out", str(tmp_path / "o"), flag, "3"],
                     f"{flag} 3 without --perturbations")
    assert not (tmp_path / "o").exists()
