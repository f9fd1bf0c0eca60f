"""Summary metrics of a flight log (5-DOF study or JSBSim host alike).

A log is a :class:`pandas.DataFrame` with ``time_s`` and unit-suffixed columns (``gamma_rad``, ``psi_rad``,
``phi_rad``, ``beta_rad``, ``gamma_cmd_rad``, ...). Reference responses are the Eq. 31 linear responses of each
channel to its own command alone (:func:`reference_response`); the decoupling figures are deviations from them.

Summary keys (:func:`summarize`): ``max_abs_bank_deg``, ``gamma_dev_deg`` (max |gamma - gamma_ref|), ``psi_dev_deg``,
``gamma_per_bank`` (gamma_dev_deg / max_abs_bank_deg, the paper's gamma/phi), ``max_abs_beta_deg``,
``max_abs_alpha_deg``, ``guard_active_s``, ``duration_s``, ``completed``, ``stop_reason``, ``psi_lag_s`` and
``gamma_lag_s`` (the track's lag behind the command itself, :func:`command_lag_s`: ``psi_dev_deg`` is measured
against the law's own reference model, which lags the command by seconds, so laws with different poles are
compared on the lag); and :func:`superposition_dev_deg` for Fig. 3c.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd

from autopilot.conventions import DEG_PER_RAD
from autopilot.errors import UserInputError


def reference_response(time_s: Sequence[float], command: Sequence[float], coefficients: Sequence[float],
                       y0: float = 0.0) -> np.ndarray:
    """Response of ``y^(n) + k_{n-1} y^(n-1) + ... + k_0 y = k_0 y_c`` (Eq. 31 for n = 3, Eq. 15 with unit DC gain)
    to ``command`` sampled at ``time_s``, from rest at ``y0``.

    Parameters
    ----------
    time_s : sequence of float
        Evenly or unevenly spaced sample times, s (the command is taken as piecewise linear between them, which is
        exact for the ramp profiles when their corners are samples).
    command : sequence of float
        y_c at the sample times (rad).
    coefficients : sequence of float
        ``(k_{n-1}, ..., k_0)``, e.g. ``(c1, b1, a1)``.
    y0 : float
        Initial output (rad); the derivatives start at zero.
    """
    t = np.asarray(time_s, dtype=float)
    u = np.asarray(command, dtype=float) - y0
    k = [float(v) for v in coefficients]
    if not k or k[-1] == 0.0:
        raise UserInputError(f"reference coefficients {coefficients!r} need a nonzero last entry (DC gain)")
    if len(t) < 2:
        return np.full(len(t), y0)
    fine = _common_grid(t)
    if fine is not None:  # samples on a grid of a finer step (a log at a fraction of the rate, plus its last frame)
        grid, idx = fine
        return reference_response(grid, np.interp(grid, t, u + y0), k, y0)[idx]
    y = _modal_foh(t, u, k)
    if y is None:  # uneven steps or repeated poles: the same discretization, sample by sample
        y = _foh_loop(t, u, k)
    return np.asarray(y) + y0


def _companion(k: list[float]) -> np.ndarray:
    """Controllable canonical form of ``k_0 / (s^n + k_{n-1} s^(n-1) + ... + k_0)``: ``x = (y, y', ...) / k_0``."""
    n = len(k)
    a = np.zeros((n, n))
    a[:-1, 1:] = np.eye(n - 1)
    a[-1, :] = [-c for c in reversed(k)]
    return a


def _foh_blocks(a: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(Ad, Bd0, Bd1)`` of the first-order-hold discretization over a step ``h`` (the command linear between
    samples, as ``scipy.signal.lsim(interp=True)``), from the augmented-matrix exponential (Van Loan):
    ``x[i+1] = Ad x[i] + Bd0 u[i] + Bd1 u[i+1]``."""
    n = len(a)
    m = np.zeros((n + 2, n + 2))
    m[:n, :n] = a * h
    m[n - 1, n] = h
    m[n, n + 1] = 1.0
    e = _expm(m)
    bd1 = e[:n, n + 1].copy()
    return e[:n, :n].copy(), e[:n, n] - bd1, bd1


def _foh_loop(t: np.ndarray, u: np.ndarray, k: list[float]) -> np.ndarray:
    """:func:`reference_response` from rest, one sample at a time (any steps, any poles)."""
    a = _companion(k)
    n = len(k)
    cache: dict[float, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
    x = np.zeros(n)
    out = np.empty(len(t))
    out[0] = 0.0
    for i, h in enumerate(np.diff(t).tolist()):
        key = round(h, 12)
        if key not in cache:
            cache[key] = _foh_blocks(a, h)
        ad, bd0, bd1 = cache[key]
        x = ad @ x + bd0 * u[i] + bd1 * u[i + 1]
        out[i + 1] = x[0]
    return k[-1] * out


def _expm(m: np.ndarray) -> np.ndarray:
    """Matrix exponential by scaling and squaring with a 20-term Taylor series (exact to rounding for the small
    matrices of :func:`reference_response`; numpy only, so a flight does not import scipy.signal, ~1 s)."""
    norm = float(np.max(np.sum(np.abs(m), axis=1)))
    s = max(0, int(math.ceil(math.log2(norm / 0.25)))) if norm > 0.25 else 0
    ms = m / 2.0 ** s
    term = np.eye(len(m))
    e = term.copy()
    for j in range(1, 21):
        term = term @ ms / j
        e = e + term
    for _ in range(s):
        e = e @ e
    return e


def _common_grid(t: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """For unevenly spaced ``t`` whose steps are whole multiples of one step ``h`` (a log every k-th frame that
    also holds the frame where the flight stopped): the grid of step ``h`` and the indices of ``t`` in it. The
    command is piecewise linear between samples either way, so the response at the samples is the same."""
    if len(t) < 3:
        return None
    d = np.diff(t)
    if np.allclose(d, d[0]) or not np.all(d > 0.0):
        return None
    levels = np.unique(np.round(d / d.min(), 6))
    for j in range(1, 1001):
        r = levels * j
        if np.all(np.abs(r - np.round(r)) < 1e-6 * r.max()):
            h = d.min() / j
            steps = np.round((t - t[0]) / h).astype(np.int64)
            return t[0] + np.arange(steps[-1] + 1) * h, steps
    return None


def _modal_foh(t: np.ndarray, u: np.ndarray, k: list[float]) -> np.ndarray | None:
    """``lsim(..., interp=True)`` of ``k0 / (s^n + k_{n-1} s^{n-1} + ... + k0)`` from rest, computed mode by mode.

    The same first-order-hold discretization as scipy's ``lsim`` (``expm`` of the augmented matrix, so the same
    ``Ad``, ``Bd0``, ``Bd1``), but the recurrence ``x[i] = Ad x[i-1] + Bd0 u[i-1] + Bd1 u[i]`` runs in the modal
    coordinates of ``Ad``, one complex first-order recursion per pole (:func:`_first_order_scan`), instead of a loop
    (a one-hour flight at 120 Hz: 0.3 s against 5 s; agrees with ``lsim`` to ~1e-13, checked in the tests).
    None where it does not apply: unevenly spaced samples, or poles too close for a well-conditioned eigenbasis.
    """
    if len(t) < 3:
        return None
    dt = t[1] - t[0]
    if not (dt > 0.0 and np.allclose(np.diff(t), dt)):
        return None
    n = len(k)
    ad, bd0, bd1 = _foh_blocks(_companion(k), dt)
    lam, v = np.linalg.eig(ad)
    if np.linalg.cond(v) > 1e6:
        return None
    vi = np.linalg.inv(v)
    c0, c1, cv = vi @ bd0, vi @ bd1, k[-1] * v[0, :]
    y = np.zeros(len(u))
    q = np.zeros(len(u), dtype=complex)
    for j in range(n):
        q[1:] = u[:-1] * c0[j] + u[1:] * c1[j]
        y = y + (cv[j] * _first_order_scan(lam[j], q)).real
    return y


def _first_order_scan(lam: complex, q: np.ndarray) -> np.ndarray:
    """``z[i] = lam z[i-1] + q[i]`` (``z[-1] = 0``) for all i at once: a log2(n)-pass prefix scan, each pass
    ``z[s:] += lam^s z[:-s]`` with s doubling (numpy only; |lam| < 1 for the stable references)."""
    z = q.copy()
    p, s = lam, 1
    while s < len(z):
        z[s:] = z[s:] + p * z[:-s]
        p, s = p * p, 2 * s
    return z


def max_abs_deg(values) -> float:
    v = np.asarray(values, dtype=float)
    return float(np.max(np.abs(v)) * DEG_PER_RAD) if v.size else float("nan")


def summarize(log: pd.DataFrame, gamma_ref_rad: Sequence[float] | None = None,
              psi_ref_rad: Sequence[float] | None = None, completed: bool = True,
              stop_reason: str = "completed") -> dict:
    """The summary metrics of one run (keys in the module docstring).

    ``gamma_ref_rad``/``psi_ref_rad`` default to the commanded values when omitted (a regulator with no command of
    its own has reference 0 either way).
    """
    for col in ("time_s", "gamma_rad", "psi_rad", "phi_rad"):
        if col not in log.columns:
            raise UserInputError(f"log has no column {col!r}")
    g_ref = np.asarray(gamma_ref_rad if gamma_ref_rad is not None else log.get("gamma_cmd_rad", 0.0 * log.gamma_rad))
    p_ref = np.asarray(psi_ref_rad if psi_ref_rad is not None else log.get("psi_cmd_rad", 0.0 * log.psi_rad))
    bank = max_abs_deg(log.phi_rad)
    gamma_dev = max_abs_deg(log.gamma_rad.to_numpy() - g_ref)
    out = {
        "max_abs_bank_deg": bank,
        "gamma_dev_deg": gamma_dev,
        "psi_dev_deg": max_abs_deg(log.psi_rad.to_numpy() - p_ref),
        "gamma_per_bank": gamma_dev / bank if bank > 0 else float("nan"),
        "max_abs_beta_deg": max_abs_deg(log.beta_rad) if "beta_rad" in log.columns else 0.0,
        "max_abs_alpha_deg": max_abs_deg(log.alpha_rad) if "alpha_rad" in log.columns else float("nan"),
        "duration_s": float(log.time_s.iloc[-1] - log.time_s.iloc[0]) if len(log) else 0.0,
        "completed": bool(completed),
        "stop_reason": str(stop_reason),
    }
    for ch in ("psi", "gamma"):  # the command the law flies: a [guidance] law's replaces the file's
        cmd = log[f"{ch}_guidance_cmd_rad"] if f"{ch}_guidance_cmd_rad" in log.columns else log.get(f"{ch}_cmd_rad")
        out[f"{ch}_lag_s"] = (command_lag_s(log.time_s, cmd, log[f"{ch}_rad"]) if cmd is not None
                              else float("nan"))
    if "guard_active" in log.columns and len(log) > 1:
        dt = float(np.median(np.diff(log.time_s)))
        out["guard_active_s"] = float(log.guard_active.astype(bool).sum() * dt)
    if "vt_fps" in log.columns:
        out["max_abs_airspeed_dev_fps"] = float(np.max(np.abs(log.vt_fps - log.vt_fps.iloc[0])))
    return out


LAG_BAND: float = 0.01
"""Settling band of :func:`command_lag_s`: 1 % of the command's last step."""


def command_lag_s(time_s: Sequence[float], command: Sequence[float], track: Sequence[float],
                  band: float = LAG_BAND) -> float:
    """Lag of ``track`` behind ``command``: the time from the command reaching its final value to the track being
    within ``band`` (1 %) of the command's last step of that value, and staying there to the end of the log.

    The command's last step is its last stretch of change (a ramp, or chained ramps without a pause): from the
    value where it started to move to the final value. For a ramp command this is the settling time after the ramp
    ends (the Eq. 31 reference with poles -1 and -1 +- 1j rad/s alone settles 2.2 s after a 3 deg/s ramp to 90 deg
    ends), so it compares laws with different poles on what a pilot sees: how long after the command stops the
    track is there.

    Returns
    -------
    float
        Seconds (0 if the track is already within the band when the command stops); NaN when the command never
        moves, or the track is not settled by the end of the log (the flight is too short or the track diverged).
    """
    t = np.asarray(time_s, dtype=float)
    c = np.asarray(command, dtype=float)
    y = np.asarray(track, dtype=float)
    if len(t) < 2:
        return float("nan")
    dc = np.abs(np.diff(c))
    moving = dc > 1e-12 * max(1.0, float(np.max(np.abs(c))))
    idx = np.flatnonzero(moving)
    if idx.size == 0:
        return float("nan")
    end = int(idx[-1]) + 1                       # first sample at the final value
    if end >= len(t) - 1:                        # still moving at the end of the log: no final value yet
        return float("nan")
    start = int(idx[-1])
    while start > 0 and moving[start - 1]:
        start -= 1
    step = c[end] - c[start]
    if abs(step) <= 1e-12:
        return float("nan")
    outside = np.flatnonzero(np.abs(y[end:] - c[end]) > band * abs(step))
    if outside.size == 0:
        return 0.0
    last_out = end + int(outside[-1])
    if last_out >= len(t) - 1:
        return float("nan")
    return float(t[last_out + 1] - t[end])


def superposition_dev_deg(combined: pd.DataFrame, parts: Sequence[pd.DataFrame],
                          channels: Sequence[str] = ("gamma", "psi")) -> dict[str, float]:
    """Max difference, per channel, between a combined run and the sum of its part runs (same time grid), deg.

    Each run is taken about its own initial value y0 (first row), so runs that start at a heading or a gamma other
    than 0 superpose: ``max |(combined - y0) - sum(part - y0_part)|``.
    """
    out = {}
    n = min([len(combined)] + [len(p) for p in parts])
    for ch in channels:
        col = f"{ch}_rad"
        total = sum(p[col].to_numpy()[:n] - p[col].iloc[0] for p in parts)
        out[ch] = max_abs_deg(combined[col].to_numpy()[:n] - combined[col].iloc[0] - total)
    return out


def damping_from_peaks(time_s: Sequence[float], y: Sequence[float], min_peaks: int = 3) -> tuple[float, float]:
    """Damping ratio and damped frequency (rad/s) of a free oscillation about an unknown (constant) level.

    Uses the successive extrema: the swings between neighbouring maxima and minima, ``A_k = |e_{k+1} - e_k|``, decay
    by ``exp(-zeta wn T/2)`` per half period whatever the level, so ``delta = 2 mean(ln(A_k / A_{k+1}))`` and
    ``zeta = delta / sqrt(4 pi^2 + delta^2)``. Raises :class:`UserInputError` with fewer than ``min_peaks`` maxima.
    """
    t = np.asarray(time_s, dtype=float)
    v = np.asarray(y, dtype=float)
    scale = float(np.ptp(v)) or 1.0
    from scipy import signal  # only here: a flight's summary does not need scipy.signal (~1 s to import)

    hi, _ = signal.find_peaks(v, prominence=1e-4 * scale)
    lo, _ = signal.find_peaks(-v, prominence=1e-4 * scale)
    if len(hi) < min_peaks:
        raise UserInputError(f"only {len(hi)} peaks in the signal; need {min_peaks} to estimate damping")
    ext = np.sort(np.concatenate([hi, lo]))
    swings = np.abs(np.diff(v[ext]))
    delta = 2.0 * float(np.mean(np.log(swings[:-1] / swings[1:])))
    zeta = delta / math.sqrt(4.0 * math.pi ** 2 + delta ** 2)
    wd = 2.0 * math.pi / float(np.mean(np.diff(t[hi])))
    return zeta, wd


# ------------------------------------------------------------------------------------------------ JSBSim flights
def altitude_reference_ft(time_s: Sequence[float], gamma_ref_rad: Sequence[float], vt_fps: Sequence[float],
                          h0_ft: float) -> np.ndarray:
    """``h_ref = h0 + integral(V sin(gamma_ref) dt)`` (trapezoid), ft: the altitude the reference flight path gives at
    the airspeed actually flown (so an airspeed error does not count as an altitude error)."""
    t = np.asarray(time_s, dtype=float)
    rate = np.asarray(vt_fps, dtype=float) * np.sin(np.asarray(gamma_ref_rad, dtype=float))
    if len(t) < 2:
        return np.full(len(t), float(h0_ft))
    inc = 0.5 * (rate[1:] + rate[:-1]) * np.diff(t)
    return float(h0_ft) + np.concatenate(([0.0], np.cumsum(inc)))


def flight_extras(log: pd.DataFrame, vt_ref_kt: float) -> dict:
    """Summary keys of a 6-DOF flight beyond :func:`summarize`: ``altitude_dev_ft`` (max |h - h_ref|, column
    ``h_ref_ft``), ``airspeed_dev_kt`` (max |V - V_trim|, true airspeed), ``min_abs_det_d_rad_s``,
    ``saturated_s``."""
    from autopilot.conventions import KT_TO_FPS

    out = {}
    if "h_ref_ft" in log.columns:
        out["altitude_dev_ft"] = float(np.max(np.abs(log.h_ft - log.h_ref_ft)))
    if "vt_fps" in log.columns:
        out["airspeed_dev_kt"] = float(np.max(np.abs(log.vt_fps / KT_TO_FPS - vt_ref_kt)))
    if "det_d_rad_s" in log.columns and log.det_d_rad_s.notna().any():
        out["min_abs_det_d_rad_s"] = float(np.min(np.abs(log.det_d_rad_s)))
    if "saturated" in log.columns and len(log) > 1:
        out["saturated_s"] = float(log.saturated.astype(bool).sum() * float(np.median(np.diff(log.time_s))))
    return out
