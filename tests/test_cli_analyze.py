"""`autopilot analyze` and the CLI frame's error handling (one line, exit code 2)."""

import subprocess
import sys

from autopilot.cli import main


def test_analyze_reports_theorem1_and_zero_dynamics(capsys):
    assert main(["analyze", "--aircraft", "f16"]) == 0
    out = capsys.readouterr().out
    assert "relative degrees d = (0, 1)" in out and "relative degrees d = (2, 2)" in out
    assert "not decouplable" in out
    assert "g_over_V*cos(phi) + q_w = 0" in out
    line = next(l for l in out.splitlines() if "inner loop (Eq. 21) at trim" in l)
    assert "stable" in line and "unstable" not in line


def test_analyze_unknown_aircraft_is_one_line_exit_2(capsys):
    assert main(["analyze", "--aircraft", "no-such-plane"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "'no-such-plane'" in err[0] and "f16" in err[0]


def test_bad_flag_is_one_line_exit_2():
    proc = subprocess.run([sys.executable, "-m", "autopilot", "analyze", "--rudder", "B7"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "'B7'" in lines[0] and "A4" in lines[0]


def test_unwritable_output_folder_is_one_line_exit_2():
    proc = subprocess.run([sys.executable, "-m", "autopilot", "paper", "--figure", "3a", "--out", "/proc/no/such"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "/proc/no" in lines[0], proc.stderr
