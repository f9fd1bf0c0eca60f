"""Issue 14, a new user's hour: each bad input is one line naming the value and what is allowed, exit 2, no
traceback, found before anything flies. One test per root cause (the cause is in each test's docstring)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from autopilot.cli import main
from autopilot.errors import UserInputError

ROOT = Path(__file__).resolve().parents[1]
TURN90 = ROOT / "runs" / "turn90.toml"
C172P_TURN = ROOT / "runs" / "compare" / "c172p_turn90.toml"
F16_DER = ROOT / "jsbsim_models" / "f16" / "derivatives.toml"


def one_line_exit_2(capsys, argv, *words) -> str:
    rc = main([str(a) for a in argv])
    cap = capsys.readouterr()
    err = cap.err.strip()
    assert rc == 2, (rc, cap.out, err)
    assert len(err.splitlines()) == 1, err
    assert "Traceback" not in err
    for w in words:
        assert w in err, err
    return err


def _bad_text_files(tmp_path: Path) -> dict[str, Path]:
    latin1 = tmp_path / "latin1.toml"
    latin1.write_bytes(TURN90.read_text().replace("90-deg right turn", "virage à droite").encode("latin-1"))
    binary = tmp_path / "binary.toml"
    binary.write_bytes(bytes(range(256)) * 4)
    return {"latin1": latin1, "binary": binary}


# ------------------------------------------------------------------ non-UTF-8 input files, every reader
@pytest.mark.parametrize("kind", ["latin1", "binary"])
@pytest.mark.parametrize("command", ["fly", "compare", "campaign", "campaign-flight", "paper", "analyze"])
def test_non_utf8_file_in_every_reader(tmp_path, capsys, kind, command):
    """Root cause: each reader called ``read_text()`` itself and only UserInputError was caught (a
    UnicodeDecodeError traceback, exit 1). Now every reader goes through autopilot.files.read_text_file."""
    bad = _bad_text_files(tmp_path)[kind]
    out = tmp_path / "o"
    argv = {
        "fly": ["fly", bad, "--out", out],
        "compare": ["compare", bad, "--out", out],
        "campaign": ["campaign", bad, "--out", out, "--no-progress"],
        "paper": ["paper", "--figure", "3a", "--derivatives", bad, "--out", out],
        "analyze": ["analyze", "--derivatives", bad],
    }
    if command == "campaign-flight":
        spec = tmp_path / "c.toml"
        spec.write_text(f'flights = ["{bad}"]\nn_per_flight = 1\n')
        argv["campaign-flight"] = ["campaign", spec, "--out", out, "--no-progress"]
    err = one_line_exit_2(capsys, argv[command], str(bad), "not UTF-8 text", "offset")
    assert not out.exists(), err


def test_campaign_results_with_a_torn_utf8_line_are_read(tmp_path):
    """A results.jsonl whose last line was cut inside a multi-byte character is read (the torn line ignored)."""
    from autopilot.campaign.runner import read_results

    p = tmp_path / "results.jsonl"
    p.write_bytes(b'{"index": 0, "status": "completed"}\n{"index": 1, "note": "\xc3')
    assert list(read_results(p)) == [0]


# ------------------------------------------------------------------ what a path is
def test_folder_device_and_symlink_loop_are_named_as_what_they_are(tmp_path, capsys):
    """Root cause: ``is_file()`` is False for all of them, and the message said "does not exist"."""
    loop = tmp_path / "loop.toml"
    os.symlink(loop, loop)
    dangling = tmp_path / "dangling.toml"
    os.symlink(tmp_path / "gone.toml", dangling)
    for path, words in ((tmp_path, "is a folder"), (Path(os.devnull), "is a device"), (loop, "symlink loop"),
                        (dangling, "dangling symlink"), (tmp_path / "none.toml", "does not exist")):
        one_line_exit_2(capsys, ["fly", path], str(path), words)
        one_line_exit_2(capsys, ["analyze", "--derivatives", path], str(path), words)
        spec = tmp_path / "c.toml"
        spec.write_text(f'flights = ["{path}"]\nn_per_flight = 1\n')
        one_line_exit_2(capsys, ["campaign", spec, "--out", tmp_path / "o", "--no-progress"], str(path), words)


# ------------------------------------------------------------------ values
def test_mistyped_derivatives_keyword_names_the_keywords(tmp_path, capsys):
    """``derivatives = "centrl"`` read as a missing file: the message now also lists the keywords it may be."""
    f = tmp_path / "f.toml"
    f.write_text('aircraft = "c172p"\nduration_s = 1\nderivatives = "centrl"\n'
                 '[initial]\naltitude_ft = 4000\nspeed_kcas = 100\n')
    one_line_exit_2(capsys, ["fly", f, "--out", tmp_path / "o"], "'centrl'", '"central"', '"identify"')


def test_negative_seed_is_refused(capsys, tmp_path):
    """Root cause: --seed went straight to numpy.random.default_rng, which raises on negative seeds."""
    one_line_exit_2(capsys, ["paper", "--figure", "3a", "--offset-sign", "random", "--seed", "-1", "--out",
                             tmp_path / "o"], "--seed", "-1", ">= 0")
    from autopilot.paper_study import Offsets

    with pytest.raises(UserInputError, match="seed"):
        Offsets(0.1, "random", -1)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "-100", "1e9"])
def test_guidance_altitude_must_be_a_finite_selectable_altitude(tmp_path, capsys, value):
    """Root cause: the [guidance] numbers were only type-checked; NaN passes min/max and the flight dived into
    the zero-g guard at 1.7-1.9 s."""
    f = tmp_path / "alt.toml"
    f.write_text(TURN90.read_text() + f"\n[guidance]\naltitude_ft = {value}\n")
    one_line_exit_2(capsys, ["fly", f, "--out", tmp_path / "o"], "altitude_ft", str(f), "allowed")


@pytest.mark.parametrize("key", ["altitude_time_constant_s", "heading_capture_s"])
def test_guidance_time_constants_must_be_finite(tmp_path, capsys, key):
    f = tmp_path / "tc.toml"
    f.write_text(TURN90.read_text() + f"\n[guidance]\naltitude_hold = true\nheading_select = true\n{key} = inf\n")
    one_line_exit_2(capsys, ["fly", f, "--out", tmp_path / "o"], key, "finite")


@pytest.mark.parametrize("poles, words", [
    ("[nan, -1, -2]", ("non-finite",)),
    ("[[-1, 1], [-1, 2], [-2, 0]]", ("conjugate",)),
])
def test_bad_poles_name_the_key_and_the_file(tmp_path, capsys, poles, words):
    """Root cause: NaN passed `real >= 0` and the law's own check ("not closed under conjugation") spoke later,
    without the key or the file."""
    f = tmp_path / "poles.toml"
    f.write_text(TURN90.read_text() + f"\n[autopilot]\ngamma_poles = {poles}\n")
    one_line_exit_2(capsys, ["fly", f, "--out", tmp_path / "o"], "gamma_poles", str(f), *words)


@pytest.mark.parametrize("command", ["fly", "compare"])
def test_duration_override_that_ends_before_a_command_is_refused(tmp_path, capsys, command):
    """Root cause: --duration replaced duration_s without the file's validation (t_s of each command within the
    flight), so `fly turn90.toml --duration 3` completed with exit 0 and never flew the turn."""
    err = one_line_exit_2(capsys, [command, TURN90, "--duration", "3", "--out", tmp_path / "o"],
                          "--duration 3", "t_s = 5", "[0, 3]")
    assert not (tmp_path / "o").exists(), err
    one_line_exit_2(capsys, [command, TURN90, "--duration", "0", "--out", tmp_path / "o"], "duration_s = 0")


def test_same_plan_in_the_file_is_refused_alike(tmp_path, capsys):
    f = tmp_path / "short.toml"
    f.write_text(TURN90.read_text().replace("duration_s = 50", "duration_s = 3"))
    one_line_exit_2(capsys, ["fly", f, "--out", tmp_path / "o"], "t_s = 5", "[0, 3]")


@pytest.mark.parametrize("text, words", [
    ("1000:5000:0", ("step > 0",)),
    ("5000:1000:1000", ("stop >= start",)),
    ("1:60000:1", ("60000 values", "1000")),
    ("1:nan:1", ("finite",)),
    ("a:b:c", ("is not a number",)),
    ("1:2", ("is not a number",)),
    ("x", ("is not a number",)),
])
def test_identify_grid_errors_keep_their_specific_message(capsys, text, words):
    """Root cause: the specific UserInputError (a ValueError) was caught by ``except ValueError`` and replaced by
    the generic "is not a number, a list a,b,c or a range"."""
    one_line_exit_2(capsys, ["identify", "--aircraft", "f16", "--altitude-ft", text, "--speed-kcas", "400"],
                    "--altitude-ft", text, *words)


# ------------------------------------------------------------------ bad --out, before anything flies
def _bad_outs(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    return {"file": (a_file, "is a file"), "proc": (Path("/proc/x"), "cannot write"),
            "under-file": (a_file / "sub", "is a file, not a folder"),
            "empty": ("", "is empty")}  # `--out "$UNSET"` was the current folder


@pytest.mark.parametrize("which", ["file", "proc", "under-file", "empty"])
@pytest.mark.parametrize("command", ["fly", "compare", "campaign", "paper"])
def test_bad_out_folder_is_found_before_flying(tmp_path, capsys, which, command):
    """Root cause: --out was first used when the results were written, after the flight or campaign (and after an
    info line). Now autopilot.files.check_output_dir runs before the first trim; one line, nothing else printed."""
    out, words = _bad_outs(tmp_path)[which]
    spec = tmp_path / "c.toml"
    spec.write_text(f'flights = ["{C172P_TURN}"]\nn_per_flight = 1\nduration_s = 5\n')
    argv = {"fly": ["fly", TURN90, "--out", out], "compare": ["compare", C172P_TURN, "--out", out],
            "campaign": ["campaign", spec, "--out", out, "--no-progress"],
            "paper": ["paper", "--figure", "3a", "--out", out]}[command]
    try:
        rc = main([str(a) for a in argv])
    except SystemExit as exc:  # a flag's argparse error (one line, exit 2)
        rc = exc.code
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == "", (rc, cap.out)
    err = cap.err.strip()
    assert len(err.splitlines()) == 1 and "--out" in err and words in err, err


@pytest.mark.parametrize("which", ["file-is-folder", "proc", "under-file", "empty"])
def test_identify_out_file_is_checked_before_trimming(tmp_path, capsys, which):
    """Root cause: ``identify --out DIR.toml`` (a folder) was written after the trims, and in some states the
    error was lost (exit 0, nothing written)."""
    folder = tmp_path / "dir.toml"
    folder.mkdir()
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    out, words = {"file-is-folder": (folder, "is a folder"), "proc": (Path("/proc/x.toml"), "cannot write"),
                  "under-file": (a_file / "x.toml", "is a file, not a folder"),
                  "empty": ("", "extension must be one of")}[which]  # `--out ""` wrote nothing, exit 0
    rc = main(["identify", "--aircraft", "f16", "--altitude-ft", "10000", "--speed-kcas", "400", "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 2 and cap.out == "", (rc, cap.out)
    assert len(cap.err.strip().splitlines()) == 1 and words in cap.err, cap.err


# ------------------------------------------------------------------ derivative magnitudes
@pytest.mark.parametrize("key, value", [("M_de", "-1e300"), ("L_p", "1e5"), ("alpha0_rad", "7"),
                                        ("V0_fps", "1e6")])
def test_physically_absurd_derivatives_are_refused(tmp_path, capsys, key, value):
    """Root cause: only finiteness was checked; M_de = -1e300 gave eigenvalues of 1e150. Bounds by unit in
    autopilot.models.derivatives.MAX_ABS_BY_UNIT."""
    text = F16_DER.read_text()
    import re

    new, n = re.subn(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M)
    assert n == 1
    f = tmp_path / "absurd.toml"
    f.write_text(new)
    one_line_exit_2(capsys, ["analyze", "--derivatives", f], key, "physically absurd", "allowed")


def test_every_committed_derivative_file_is_within_the_bounds():
    from autopilot.models.derivatives import MAX_ABS_BY_UNIT, UNITS, Derivatives

    assert set(UNITS.values()) <= set(MAX_ABS_BY_UNIT)
    for f in sorted((ROOT / "jsbsim_models").glob("*/derivatives.toml")):
        d = Derivatives.load(f)
        for k, v in d.as_dict().items():
            margin = 10.0 if UNITS[k] in ("1/s", "1/s^2", "-") else 1.0  # the derivatives proper: 10x margin
            assert abs(v) <= MAX_ABS_BY_UNIT[UNITS[k]] / margin, (f, k, v)


# ------------------------------------------------------------------ --realtime flags
def test_rate_factor_needs_realtime_and_a_sane_value(tmp_path, capsys):
    one_line_exit_2(capsys, ["fly", TURN90, "--rate-factor", "2", "--out", tmp_path / "o"], "--realtime")
    for v in ("0", "-1", "nan", "1000"):
        one_line_exit_2(capsys, ["fly", TURN90, "--realtime", "--rate-factor", v, "--out", tmp_path / "o"],
                        "--rate-factor", "allowed")
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
@pytest.mark.jsbsim
def test_grid_with_no_trimmable_point_is_one_error_line(capfd):
    """Root cause: the skip line of every failed point was printed before the "no grid point trimmed" error."""
    rc = main(["identify", "--aircraft", "c172p", "--altitude-ft", "13000,14000", "--speed-kcas", "100,105",
               "--method", "central"])
    cap = capfd.readouterr()
    err = cap.err.strip()
    assert rc == 2, (rc, cap.out, err)
    assert len(err.splitlines()) == 1 and "no grid point trimmed (4 tried)" in err and "skipped" not in err, err


def test_campaign_duration_that_ends_before_a_command_is_refused(tmp_path, capsys):
    """Same root cause in campaigns: `duration_s` of a campaign shortened every flight without the file's check."""
    spec = tmp_path / "c.toml"
    spec.write_text(f'flights = ["{TURN90}"]\nn_per_flight = 1\nduration_s = 3\n')
    one_line_exit_2(capsys, ["campaign", spec, "--out", tmp_path / "o", "--no-progress"], str(spec),
                    "duration_s = 3", "t_s = 5", "[0, 3]")
    assert not (tmp_path / "o").exists()
