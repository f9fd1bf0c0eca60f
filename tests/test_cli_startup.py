"""The CLI imports per command (start-up time, issue 14): `autopilot --help` imports no command, `fly` builds its
parser without sympy, scipy or matplotlib, and a flight with --no-plots never imports scipy.signal or matplotlib.
Checked on sys.modules in a fresh interpreter (timings are in benchmarks/bench_startup.py, not here)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

HEAVY = ("sympy", "scipy", "scipy.signal", "scipy.linalg", "matplotlib", "pandas", "jsbsim")
PROBE = """
import json, sys
from autopilot.cli import main
try:
    rc = main(sys.argv[1:])
except SystemExit as exc:
    rc = exc.code
print(json.dumps({"rc": rc, "modules": [m for m in %r if m in sys.modules]}), file=sys.stderr)
"""


def _modules(*argv: str) -> tuple[int, set[str]]:
    done = subprocess.run([sys.executable, "-c", PROBE % (HEAVY,), *argv], capture_output=True, text=True,
                          timeout=300)
    info = json.loads(done.stderr.strip().splitlines()[-1])
    return info["rc"], set(info["modules"])


def test_top_level_help_imports_no_command():
    rc, mods = _modules("--help")
    assert rc == 0 and mods == set(), mods


@pytest.mark.parametrize("command", ["fly", "compare", "campaign", "identify"])
def test_command_help_imports_no_scipy_sympy_or_matplotlib(command):
    rc, mods = _modules(command, "--help")
    assert rc == 0
    assert not mods & {"sympy", "scipy", "scipy.signal", "matplotlib", "jsbsim"}, mods


def test_registry_names_every_command_module():
    from autopilot import cli

    for name in cli.COMMANDS:
        assert (Path(cli.__file__).parent / f"{name}.py").is_file(), name


@pytest.mark.slow
@pytest.mark.jsbsim
def test_a_flight_without_plots_imports_neither_scipy_signal_nor_matplotlib(tmp_path):
    f = tmp_path / "level.toml"
    f.write_text('aircraft = "f16"\nduration_s = 0.5\n[initial]\naltitude_ft = 10000\nspeed_kcas = 400\n')
    rc, mods = _modules("fly", str(f), "--no-plots", "--quiet", "--out", str(tmp_path / "o"))
    assert rc == 0
    assert "jsbsim" in mods and not mods & {"scipy.signal", "scipy.linalg", "matplotlib"}, mods


@pytest.mark.slow
@pytest.mark.jsbsim
@pytest.mark.parametrize("aircraft, altitude_ft, speed_kcas", [("f16", 10000, 400), ("c172p", 4000, 100)])
def test_a_flight_whose_analysis_is_cached_imports_no_sympy(tmp_path, aircraft, altitude_ft, speed_kcas):
    """The generated laws (f16: Eq. 21, Eq. 29, Eq. 17; c172p: the direct law and its sideslip rudder) and the
    zero-dynamics check are in the disk cache after one flight: the next flight (a fresh process, the same cache)
    imports no sympy, and flies the same."""
    f = tmp_path / "level.toml"
    f.write_text(f'aircraft = "{aircraft}"\nduration_s = 0.5\n[initial]\naltitude_ft = {altitude_ft}\n'
                 f'speed_kcas = {speed_kcas}\n')
    env_cache = tmp_path / "cache"
    import os

    def fly(out: str) -> tuple[int, set[str]]:
        done = subprocess.run([sys.executable, "-c", PROBE % (HEAVY,), "fly", str(f), "--no-plots", "--quiet",
                               "--out", str(tmp_path / out)], capture_output=True, text=True, timeout=300,
                              env={**os.environ, "ASSEO_AUTOPILOT_CACHE": str(env_cache)})
        info = json.loads(done.stderr.strip().splitlines()[-1])
        return info["rc"], set(info["modules"])

    rc1, mods1 = fly("first")
    assert rc1 == 0 and "sympy" in mods1  # an empty cache: derived with the engine
    rc2, mods2 = fly("second")
    assert rc2 == 0 and "sympy" not in mods2, mods2
    import pandas as pd

    a, b = (pd.read_parquet(tmp_path / o / "log.parquet") for o in ("first", "second"))
    assert a.equals(b)
