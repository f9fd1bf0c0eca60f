"""pytest for users of the autopilot: fixtures that fly, assertions that read like the claim.

Registered as a pytest plugin (entry point ``pytest11``: ``autopilot = "autopilot.testing"``), so after
``pip install asseo-autopilot`` a user's test folder has the fixtures without a ``conftest.py``::

    def test_my_turn(autopilot_flight):
        result = autopilot_flight("flights/my-turn.toml")
        assert_decoupled(result, gamma_per_bank=0.002)
        assert_held(result, psi_deg=0.05, beta_deg=0.5)

Fixtures (each a factory: call it with what to fly):

* ``autopilot_flight(path, inner_loop="auto")``: a TOML flight file (``autopilot fly``'s loop);
* ``autopilot_script(path, **attach_config)``: a JSBSim XML script with the plugin loaded;
* ``autopilot_session(fdm, **attach_config)``: :func:`autopilot.attach` on the user's own ``FGFDMExec``; returns
  the :class:`~autopilot.host.plugin.Autopilot`; ``session_result(ap)`` turns it into a :class:`FlightRecord`.

Assertions take a :class:`FlightRecord` (or anything :func:`record` accepts: a ``FlightResult``, a script result,
an attached ``Autopilot``) and fail with the figures and the worst moment (time and the signals there). Each
checks first that the flight completed: a flight that lost control fails with its stop reason.

Importing this module does not import jsbsim (pytest loads it in every session of the environment).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pytest

DEG_PER_RAD = 180.0 / math.pi


@dataclass
class FlightRecord:
    """What the assertions read: the log (``time_s``, ``gamma_rad``, ``gamma_ref_rad``, ``psi_rad``,
    ``psi_ref_rad``, ``phi_rad``, ``beta_rad``, ``h_ft``, ``h_ref_ft``...), the summary, whether it completed."""

    log: pd.DataFrame
    summary: dict[str, Any]
    completed: bool
    stop_reason: str
    name: str = ""
    source: Any = field(default=None, repr=False)


def record(obj: Any) -> FlightRecord:
    """A :class:`FlightRecord` from a ``FlightResult`` (flight file), a ``ScriptResult``, an ``Autopilot`` or a
    record."""
    if isinstance(obj, FlightRecord):
        return obj
    from autopilot.host.flight import FlightResult
    from autopilot.host.plugin import Autopilot
    from autopilot.host.script import ScriptResult

    if isinstance(obj, FlightResult):
        return FlightRecord(obj.log, obj.summary, obj.completed, obj.stop_reason, obj.plan.name, obj)
    if isinstance(obj, ScriptResult):
        return FlightRecord(obj.autopilot.log(), obj.summary, obj.completed, obj.stop_reason, obj.script.stem, obj)
    if isinstance(obj, Autopilot):
        s = obj.summary()
        return FlightRecord(obj.log(), s, bool(s["completed"]), obj.status_reason, obj.fdm.name, obj)
    raise TypeError(f"cannot read a flight from {type(obj).__name__}")


# ------------------------------------------------------------------------------------------------ flying
def fly_flight_file(path: str | Path, inner_loop: str = "auto") -> FlightRecord:
    """Fly a TOML flight file as ``autopilot fly`` does."""
    from autopilot.host import wiring
    from autopilot.scenarios.flight_file import load_flight

    result, _host = wiring.fly_plan(load_flight(Path(path)), inner_loop=inner_loop)
    return record(result)


def fly_script(path: str | Path, **config) -> FlightRecord:
    """Run a JSBSim XML script with the plugin loaded (:func:`autopilot.host.script.fly_script`)."""
    from autopilot.host.script import fly_script as _fly

    return record(_fly(path, **config))


# ------------------------------------------------------------------------------------------------ assertions
def _check_completed(r: FlightRecord) -> None:
    if not r.completed:
        raise AssertionError(f"{r.name or 'flight'} did not complete: {r.stop_reason}")


def _moment(log: pd.DataFrame, i: int, cols=("gamma_rad", "gamma_ref_rad", "psi_rad", "psi_ref_rad", "phi_rad",
                                               "beta_rad")) -> str:
    row = log.iloc[i]
    parts = [f"t = {row.time_s:.2f} s"]
    for c in cols:
        if c in log.columns:
            parts.append(f"{c.replace('_rad', '')} {row[c] * DEG_PER_RAD:.4f} deg")
    if "h_ft" in log.columns:
        parts.append(f"h {row.h_ft:.1f} ft")
    return ", ".join(parts)


def assert_decoupled(result: Any, gamma_per_bank: float = 0.002, max_beta_deg: float | None = None) -> None:
    """max |gamma - gamma_ref| / max |bank| <= ``gamma_per_bank`` (the paper's gamma/phi figure, both in deg), and
    max |beta| <= ``max_beta_deg`` when given."""
    r = record(result)
    _check_completed(r)
    log = r.log
    dev = np.abs(log.gamma_rad.to_numpy() - log.gamma_ref_rad.to_numpy())
    bank = np.abs(log.phi_rad.to_numpy())
    i, j = int(np.argmax(dev)), int(np.argmax(bank))
    if not bank[j] > 0:
        raise AssertionError(f"{r.name}: no bank in the flight; gamma/bank is undefined")
    ratio = dev[i] / bank[j]
    msg = []
    if not ratio <= gamma_per_bank:
        msg.append(f"gamma/bank = {ratio:.3g} > {gamma_per_bank:g} (max |gamma - gamma_ref| {dev[i] * DEG_PER_RAD:.4f}"
                   f" deg, max |bank| {bank[j] * DEG_PER_RAD:.2f} deg); worst moment: {_moment(log, i)}")
    if max_beta_deg is not None:
        b = np.abs(log.beta_rad.to_numpy())
        k = int(np.argmax(b))
        if not b[k] * DEG_PER_RAD <= max_beta_deg:
            msg.append(f"max |beta| = {b[k] * DEG_PER_RAD:.3f} deg > {max_beta_deg:g} deg; worst moment: "
                       f"{_moment(log, k)}")
    if msg:
        raise AssertionError(f"{r.name}: not decoupled: " + "; ".join(msg))


def assert_held(result: Any, gamma_deg: float | None = None, psi_deg: float | None = None,
                altitude_ft: float | None = None, beta_deg: float | None = None) -> None:
    """The commands were held: max |gamma - gamma_ref| <= ``gamma_deg``, max |psi - psi_ref| <= ``psi_deg``,
    max |h - h_ref| <= ``altitude_ft``, max |beta| <= ``beta_deg`` (each when given)."""
    r = record(result)
    _check_completed(r)
    log = r.log
    msg = []
    for label, tol, y, ref, unit, scale in (
            ("gamma", gamma_deg, "gamma_rad", "gamma_ref_rad", "deg", DEG_PER_RAD),
            ("psi", psi_deg, "psi_rad", "psi_ref_rad", "deg", DEG_PER_RAD),
            ("altitude", altitude_ft, "h_ft", "h_ref_ft", "ft", 1.0),
            ("beta", beta_deg, "beta_rad", None, "deg", DEG_PER_RAD)):
        if tol is None:
            continue
        e = np.abs(log[y].to_numpy() - (log[ref].to_numpy() if ref else 0.0)) * scale
        i = int(np.argmax(e))
        if not e[i] <= tol:
            msg.append(f"max |{label}{' - ' + label + '_ref' if ref else ''}| = {e[i]:.4g} {unit} > {tol:g} {unit}; "
                       f"worst moment: {_moment(log, i)}")
    if msg:
        raise AssertionError(f"{r.name}: not held: " + "; ".join(msg))


def assert_superposes(combined: Any, parts: list, gamma_deg: float = 0.05, psi_deg: float = 0.05) -> None:
    """The combined flight equals the sum of its parts (each about its own start), within ``gamma_deg`` and
    ``psi_deg`` (the paper's Fig. 3c against 3a + 3b)."""
    c = record(combined)
    ps = [record(p) for p in parts]
    for r in (c, *ps):
        _check_completed(r)
    n = min([len(c.log)] + [len(p.log) for p in ps])
    msg = []
    for ch, tol in (("gamma", gamma_deg), ("psi", psi_deg)):
        col = f"{ch}_rad"
        total = sum(p.log[col].to_numpy()[:n] - p.log[col].iloc[0] for p in ps)
        e = np.abs(c.log[col].to_numpy()[:n] - c.log[col].iloc[0] - total) * DEG_PER_RAD
        i = int(np.argmax(e))
        if not e[i] <= tol:
            msg.append(f"{ch}: max |combined - sum of parts| = {e[i]:.4f} deg > {tol:g} deg at t = "
                       f"{c.log.time_s.iloc[i]:.2f} s (combined {c.log[col].iloc[i] * DEG_PER_RAD:.4f} deg)")
    if msg:
        raise AssertionError(f"{c.name}: does not superpose: " + "; ".join(msg))


def assert_bumpless(result: Any, gamma_deg: float = 0.1, bank_deg: float = 1.0) -> None:
    """Every engagement moved gamma by at most ``gamma_deg`` and bank by at most ``bank_deg`` in its first 3 s
    beyond what the aircraft was already doing (:func:`autopilot.host.plugin.engagement_transient`; the window
    ends at the first command, so command a while after engaging to check the full 3 s)."""
    r = record(result)
    engs = r.summary.get("engagements")
    if not engs:
        raise AssertionError(f"{r.name}: no engagement to check")
    msg = []
    for k, e in enumerate(engs):
        for key, tol in (("engage_gamma_dev_deg", gamma_deg), ("engage_bank_dev_deg", bank_deg)):
            v = e.get(key, math.nan)
            if not v <= tol:
                msg.append(f"engagement {k} at t = {e.get('t_engage_s', math.nan):.2f} s: {key} = {v:.4g} > {tol:g}")
    if msg:
        raise AssertionError(f"{r.name}: engagement transient: " + "; ".join(msg))


# ------------------------------------------------------------------------------------------------ fixtures
@pytest.fixture
def autopilot_flight():
    """Factory: ``autopilot_flight(path, inner_loop="auto") -> FlightRecord`` (a TOML flight file)."""
    return fly_flight_file


@pytest.fixture
def autopilot_script():
    """Factory: ``autopilot_script(path, **attach_config) -> FlightRecord`` (a JSBSim XML script)."""
    return fly_script


@pytest.fixture
def autopilot_session():
    """Factory: ``autopilot_session(fdm, **attach_config) -> Autopilot`` on the user's ``FGFDMExec``."""
    from autopilot.host.plugin import attach

    return attach


@pytest.fixture
def session_result():
    """``session_result(ap) -> FlightRecord`` of an attached autopilot."""
    return record


__all__ = ["FlightRecord", "record", "fly_flight_file", "fly_script", "assert_decoupled", "assert_held",
           "assert_superposes", "assert_bumpless"]
