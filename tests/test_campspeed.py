"""Campaign speed (issue 12) without changing a float: what the per-flight set-up now skips, caches or does another
way gives the same results to the bit.

* :func:`autopilot.theory.fuse._drop_dead` counts loads once instead of sweeping the tree per pass: the same trees;
* the sensor chain adds its noise in Python floats instead of a numpy round trip: the same measured snapshots;
* a campaign's table (``flights.parquet``) is the same cell by cell with 1 or 2 local workers, on Dask, with the
  still-air law built or not (``flights.DEFER_LAW``), and a flight is the same whatever its worker flew before
  (a fresh FDM per flight, ``flights.REUSE_FDM = False``; a reused one differed in the 14th digit).
"""

from __future__ import annotations

import ast
import copy
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from autopilot.campaign import backends
from autopilot.campaign import flights as F
from autopilot.campaign.sensors import SensedLaw
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.laws.interface import SurfaceLimits, TrimCommands
from autopilot.laws.paper.six_dof import HostAutopilot, HostConfig
from autopilot.models.derivatives import Derivatives
from autopilot.theory import fuse as fuse_mod
from fakes import EchoLaw

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "jsbsim_models"
TRIM = TrimCommands(elevator_rad=-0.02, aileron_rad=0.001, rudder_rad=0.002, throttle_norm=0.6, vt_fps=400.0,
                    gamma_rad=0.0, psi_rad=0.3, alpha_rad=0.05)
LIMITS = (SurfaceLimits(-0.3, 0.2, 1.0), SurfaceLimits(-0.25, 0.25), SurfaceLimits(-0.3, 0.3))


def _drop_dead_by_sweeps(fn_node: ast.FunctionDef) -> None:
    """The former form of ``_drop_dead``: sweep the whole tree until a sweep removes nothing."""
    while True:
        loads = {n.id for n in ast.walk(fn_node) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Load)}
        removed = False

        def keep(stmt: ast.stmt) -> bool:
            nonlocal removed
            if isinstance(stmt, ast.Assign) and fuse_mod._pure(stmt.value) and all(  # noqa: SLF001
                    isinstance(tn, ast.Name) and tn.id not in loads
                    for tg in stmt.targets for tn in (tg.elts if isinstance(tg, ast.Tuple) else [tg])):
                removed = True
                return False
            return True

        for n in ast.walk(fn_node):
            for field in ("body", "orelse"):
                block = getattr(n, field, None)
                if isinstance(block, list) and block and isinstance(block[0], ast.stmt):
                    setattr(n, field, [s for s in block if keep(s)] or [ast.Pass()])
        if not removed:
            return


def test_drop_dead_gives_the_trees_of_the_sweeps(monkeypatch):
    real = fuse_mod._drop_dead  # noqa: SLF001
    seen = []

    def both(node):
        ref = copy.deepcopy(node)
        before = len(list(ast.walk(node)))
        _drop_dead_by_sweeps(ref)
        real(node)
        assert ast.dump(node) == ast.dump(ref)
        seen.append(before - len(list(ast.walk(node))))

    monkeypatch.setattr(fuse_mod, "_drop_dead", both)
    f16 = Derivatives.load(MODELS / "f16" / "derivatives.toml")
    c172p = Derivatives.load(MODELS / "c172p" / "derivatives.toml")
    HostAutopilot(f16, TRIM, LIMITS, HostConfig())   # the two-loop law (c172p: unstable zero dynamics, not built)
    HostAutopilot(f16, TRIM, LIMITS, HostConfig.robust())
    for d in (f16, c172p):
        HostDirectAutopilot(d, TRIM, LIMITS, DirectHostConfig())
        HostDirectAutopilot(d, TRIM, LIMITS, DirectHostConfig.robust())
    assert len(seen) == 6 and min(seen) > 0  # every law's step had dead stores to drop




def test_sensor_noise_is_the_numpy_sum_to_the_bit():
    noise = {"angles_deg": 0.05, "rates_deg_s": 0.1, "vt_fps": 0.3, "h_ft": 1.0}
    law = SensedLaw(EchoLaw(), noise, 7, 0.0, 1 / 120, block=64)   # blocks of 64: the refill is crossed
    rng = np.random.default_rng(7)
    sigma = law.sigma
    ref_rng = np.random.default_rng(3)
    buf = None
    for k in range(300):
        s = tuple(ref_rng.normal(0.0, 100.0, 12).tolist())
        law.step(s, (0.0,), 0.0, 0.0)
        if k % 64 == 0:
            buf = rng.standard_normal((64, 12)) * sigma
        expected = tuple((np.asarray(s) + buf[k % 64]).tolist())   # the former per-frame form
        assert law.inner.seen == expected
    with pytest.raises(ValueError, match="snapshot of 3 signals; the sensors measure 12"):
        law.step((1.0, 2.0, 3.0), (0.0,), 0.0, 0.0)
    # a non-finite measurement is not handed to the law (the true snapshot is)
    s = (math.nan,) + (1.0,) * 11
    law.step(s, (0.0,), 0.0, 0.0)
    assert law.inner.seen is s


def test_dask_batches_cover_the_indices_in_order():
    idx = list(range(5, 305))
    b = backends.dask_batches(idx, 2)
    assert [i for batch in b for i in batch] == idx and max(map(len, b)) == backends.DASK_BATCH_MAX
    assert len(backends.dask_batches(idx, 200)) == 300     # more workers: one flight per task
    assert backends.dask_batches([], 2) == []


# ------------------------------------------------------------------------------------------------ on JSBSim
def _campaign(tmp_path: Path, n: int = 2, duration_s: float = 8.0):
    import tomli_w

    from autopilot.campaign.spec import load_campaign

    p = tmp_path / "speed.toml"
    p.write_text(tomli_w.dumps({
        "name": "speed", "flights": [str(ROOT / "runs" / "compare" / "c172p_turn90.toml"),
                                     str(ROOT / "runs" / "turn90.toml")],
        "n_per_flight": n, "seed": 5, "duration_s": duration_s, "twins": True,
        "autopilots": ["decoupling", "classical"],
        "perturbations": {"derivative_error": 0.1, "turbulence": "moderate", "turbulence_source": "host",
                          "wind_kt": 10, "sensor_delay_s": 0.01,
                          "sensor_noise": {"angles_deg": 0.05, "rates_deg_s": 0.1, "vt_fps": 0.3, "h_ft": 1.0}}}))
    return load_campaign(p)


def _table(out: Path) -> pd.DataFrame:
    """The run folder's written table (``flights.parquet``, or ``flights.csv`` without pyarrow)."""
    t = pd.read_parquet(out / "flights.parquet") if (out / "flights.parquet").is_file() else \
        pd.read_csv(out / "flights.csv")
    return t.drop(columns=["wall_s", "pid"]).reset_index(drop=True)


def _assert_same_cells(a: pd.DataFrame, b: pd.DataFrame) -> None:
    assert list(a.columns) == list(b.columns) and len(a) == len(b)
    for c in a.columns:
        for x, y in zip(a[c].tolist(), b[c].tolist()):
            assert x == y or (isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y)), \
                (c, x, y)


@pytest.mark.jsbsim
@pytest.mark.slow
def test_a_campaign_table_is_the_same_to_the_bit_whatever_flies_it(tmp_path, monkeypatch):
    """1 worker, 2 workers, Dask (batches), the still-air law built or not: the same ``flights.parquet`` cell by
    cell (a fresh FDM per flight: no flight depends on what its worker flew before)."""
    from autopilot.campaign.runner import run_campaign

    spec = _campaign(tmp_path)
    one = run_campaign(spec, tmp_path / "one", workers=1, progress=False)
    assert one.report["completed"] + one.report["failed"] == spec.n_flights == 8
    assert one.report["completed"] >= 6
    ref = _table(tmp_path / "one")
    run_campaign(spec, tmp_path / "two", workers=2, progress=False)
    _assert_same_cells(ref, _table(tmp_path / "two"))
    monkeypatch.setattr(F, "DEFER_LAW", False)   # forked workers inherit it
    run_campaign(spec, tmp_path / "built", workers=1, progress=False)
    _assert_same_cells(ref, _table(tmp_path / "built"))
    monkeypatch.setattr(F, "DEFER_LAW", True)
    pytest.importorskip("distributed")
    run_campaign(spec, tmp_path / "dask", workers=2, backend="dask", progress=False)
    _assert_same_cells(ref, _table(tmp_path / "dask"))


@pytest.mark.jsbsim
def test_a_flight_is_the_same_whatever_its_worker_flew_before():
    """Job 1 (c172p) flown first in a process, then after job 0 (c172p) and after an f16 job: identical rows. With
    the worker's FDM reused (``REUSE_FDM = True``) they differed (measured: gamma_dev_deg 0.9411293995312304 vs
    0.9411293995312267)."""
    import tempfile

    spec = _campaign(Path(tempfile.mkdtemp()), duration_s=6.0)
    from autopilot.host.jsbsim_adapter import quiet_stdout

    def row(i):
        r = F.fly_job(spec, i)
        return {k: v for k, v in r.items() if k not in ("wall_s", "pid")}

    with quiet_stdout():
        F._FDMS.clear()  # noqa: SLF001
        first = row(1)
        row(0)
        after_c172p = row(1)
        row(2)
        after_f16 = row(1)
    assert first["status"] == "completed"
    for other in (after_c172p, after_f16):
        assert other.keys() == first.keys()
        for k, v in first.items():
            assert v == other[k] or (isinstance(v, float) and math.isnan(v) and math.isnan(other[k])), k


def test_the_direct_host_law_compiles_only_the_law_that_flies(monkeypatch):
    """HostDirectAutopilot designs its gains through up to three DirectAutopilot instances (configured error
    poles, pole schedule, psi rate cap); only the last one's rows are compiled and its rudder designed (on first
    use), and it is the same law as one built with those gains directly."""
    from autopilot.laws.direct import law as law_mod

    d = Derivatives.load(MODELS / "f16" / "derivatives.toml")
    base = HostDirectAutopilot(d, TRIM, LIMITS, DirectHostConfig())
    poles = tuple(1.2 * complex(z) for z in base.law.gains.gamma_error_poles)
    calls = []
    real = law_mod._compiled  # noqa: SLF001
    monkeypatch.setattr(law_mod, "_compiled", lambda *a: calls.append(a) or real(*a))
    law = HostDirectAutopilot(d, TRIM, LIMITS, DirectHostConfig(gamma_error_poles=poles))
    assert len(calls) == 1   # two DirectAutopilot instances designed, one compiled
    direct = law_mod.DirectAutopilot(d, gains=law.law.gains, rudder_poles=law.law._rudder_poles)  # noqa: SLF001
    assert law.law.gains == direct.gains
    rng = np.random.default_rng(2)
    for _ in range(200):
        args = tuple(rng.normal(0.0, 0.1, 8).tolist())
        assert law.law._law.raw(*args) == direct._law.raw(*args)  # noqa: SLF001


_COLD_WARM = """
import sys
from dataclasses import replace
from autopilot.host import wiring
from autopilot.scenarios.flight_file import load_flight
plan = replace(load_flight(sys.argv[1]), duration_s=6.0)
logs = [wiring.fly_plan(plan)[0].log.to_numpy().tobytes() for _ in range(2)]
print(logs[0] == logs[1])
"""


@pytest.mark.slow
@pytest.mark.jsbsim
def test_an_identified_aircraft_flies_the_same_with_a_cold_and_a_warm_cache(tmp_path):
    """An aircraft without a project configuration (the A320) is identified and its law shaped (the pole rule) at
    prepare time; the first flight in a fresh process with an empty disk cache computes both, the second reads
    them. The two logs must be the same to the bit: identification and the rule run on an FDM of their own, so
    the flight's FDM starts its trim from the same state either way (before the fix the elevator differed by up
    to 0.0027 deg). A fresh interpreter, so no in-process cache of another test warms the first flight."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, ASSEO_AUTOPILOT_CACHE=str(tmp_path / "cache"))
    out = subprocess.run([sys.executable, "-c", _COLD_WARM, str(ROOT / "runs" / "fleet" / "A320-turn90.toml")],
                         env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().splitlines()[-1] == "True"
