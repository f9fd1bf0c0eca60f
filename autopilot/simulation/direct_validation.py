"""5-DOF validation of :class:`~autopilot.laws.direct.law.DirectAutopilot`: a sampled-data loop like the JSBSim host's.

The plant is the paper's real aircraft (Eqs. A1-A3, :class:`~autopilot.models.real_aircraft.RealAircraft`) on the
identified derivatives of an aircraft; the law runs once per frame (default 1/120 s, JSBSim's rate) and its surfaces
are held over the frame (RK4 for the plant, Euler for the controller state, as a host integrates it). The law's
q_w is measured as ``q - alpha_dot`` with alpha_dot from A1b at the surfaces currently applied (JSBSim's
``aero/alphadot-rad_sec`` is likewise computed from the last frame), which breaks the algebraic loop that Z_de would
otherwise close through the elevator. Altitude is ``h_dot = V0 sin(gamma)``.

Scored like a JSBSim flight (:func:`autopilot.host.flight.summarize_flight`): gamma and psi against the exact Eq. 31
response of the commands (:func:`autopilot.metrics.reference_response` with the law's reference coefficients,
columns ``gamma_ref_rad``/``psi_ref_rad``), altitude against :func:`autopilot.metrics.altitude_reference_ft` of that
gamma reference at the airspeed flown (``h_ref_ft``). The law's own forward-Euler reference states are logged as
``gamma_model_rad``/``psi_model_rad``.

Profiles (all breakpoints on whole seconds): :func:`turn90` (a 90-deg turn at the steady rate of ``bank_deg``),
:func:`climb` (gamma ramp to 3 deg at 1 deg/s), and the paper's Fig. 3a/3b/3c
(:func:`autopilot.scenarios.paper_profiles.figure_profile`).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from autopilot import metrics
from autopilot.conventions import DEG_PER_RAD, RAD_PER_DEG
from autopilot.errors import FlightStopped
from autopilot.laws.interface import Snapshot
from autopilot.laws.direct.law import DirectAutopilot
from autopilot.models.real_aircraft import RealAircraft
from autopilot.scenarios.paper_profiles import Profile, Ramp, figure_profile

DT_S: float = 1.0 / 120.0


def turn90(g_over_V: float, bank_deg: float = 30.0, start_s: float = 2.0, hold_s: float = 20.0) -> Profile:
    """psi_c ramps by 90 deg at the steady turn rate of ``bank_deg`` (rounded to whole seconds), then holds."""
    rate = g_over_V * math.tan(bank_deg * RAD_PER_DEG)
    ramp_s = float(max(1, round(0.5 * math.pi / rate)))
    psi = Ramp((0.0, start_s, start_s + ramp_s), (0.0, 0.0, 0.5 * math.pi))
    return Profile("turn90", start_s + ramp_s + hold_s, Ramp.zero(), psi)


def climb(gamma_deg: float = 3.0, rate_deg_s: float = 1.0, start_s: float = 2.0, hold_s: float = 30.0) -> Profile:
    """gamma_c ramps to ``gamma_deg`` at ``rate_deg_s``, then holds; psi_c = 0."""
    ramp_s = float(max(1, round(abs(gamma_deg) / rate_deg_s)))
    gam = Ramp((0.0, start_s, start_s + ramp_s), (0.0, 0.0, gamma_deg * RAD_PER_DEG))
    return Profile("climb", start_s + ramp_s + hold_s, gam, Ramp.zero())


def profile(name: str, g_over_V: float) -> Profile:
    """``turn90``, ``climb``, ``3a``, ``3b`` or ``3c``."""
    if name == "turn90":
        return turn90(g_over_V)
    if name == "climb":
        return climb()
    return figure_profile(name, g_over_V)


def fly(aircraft: RealAircraft, law: DirectAutopilot, prof: Profile, dt_s: float = DT_S) -> tuple[pd.DataFrame, str]:
    """Fly ``prof``; returns the log (``time_s`` and unit-suffixed columns) and the stop reason."""
    d = aircraft.derivs
    x = tuple(aircraft.trim_state())
    xc = law.initial_state()
    u = (0.0, 0.0, 0.0)
    h_ft = 0.0
    steps = int(round(prof.duration_s / dt_s))
    rows = []
    reason = "completed"

    def f(_t, xx):
        return aircraft.derivatives(xx, u)

    for k in range(steps + 1):
        t = k * dt_s
        beta, _alpha, p, q, r, phi, gamma, psi = x[:8]
        snap = Snapshot(q_w_rad_s=aircraft.q_w(x, u[0]), q_rad_s=q, p_rad_s=p, r_rad_s=r, phi_rad=phi,
                        beta_rad=beta, gamma_rad=gamma, psi_rad=psi)
        gc, pc = prof.gamma_cmd_rad(t), prof.psi_cmd_rad(t)
        try:
            out = law.step(snap, xc, gc, pc)
        except FlightStopped as exc:
            reason = exc.reason
            break
        u = (out.elevator_rad, out.aileron_rad, out.rudder_rad)
        rows.append((t,) + x[:8] + (h_ft, gc, pc, out.gamma_ref_rad, out.psi_ref_rad) + u)
        if k == steps:
            break
        k1 = f(t, x)
        k2 = f(t, tuple(a + 0.5 * dt_s * b for a, b in zip(x, k1)))
        k3 = f(t, tuple(a + 0.5 * dt_s * b for a, b in zip(x, k2)))
        k4 = f(t, tuple(a + dt_s * b for a, b in zip(x, k3)))
        x_new = tuple(a + dt_s / 6.0 * (b + 2 * c + 2 * e + g) for a, b, c, e, g in zip(x, k1, k2, k3, k4))
        h_ft += dt_s * d.V0_fps * 0.5 * (math.sin(x[6]) + math.sin(x_new[6]))
        xc = tuple(a + dt_s * b for a, b in zip(xc, out.state_dot))
        x = x_new
        if not all(math.isfinite(v) for v in x) or abs(x[0]) > 0.5 or abs(x[1]) > 0.5:
            reason = f"diverged at t = {t + dt_s:.2f} s"
            break
    cols = ("time_s", "beta_rad", "alpha_rad", "p_rad_s", "q_rad_s", "r_rad_s", "phi_rad", "gamma_rad", "psi_rad",
            "h_ft", "gamma_cmd_rad", "psi_cmd_rad", "gamma_model_rad", "psi_model_rad", "elevator_rad", "aileron_rad",
            "rudder_rad")
    log = pd.DataFrame(rows, columns=list(cols))
    log["vt_fps"] = d.V0_fps
    return log, reason


def add_references(log: pd.DataFrame, law: DirectAutopilot) -> pd.DataFrame:
    """``gamma_ref_rad``, ``psi_ref_rad`` (exact Eq. 31 responses of the commands with the law's reference
    coefficients, from rest at the first command) and ``h_ref_ft`` into ``log`` (in place); returns it."""
    kg, kp = law.gains.reference_coefficients
    if len(log):
        g0, p0 = float(log.gamma_cmd_rad.iloc[0]), float(log.psi_cmd_rad.iloc[0])
        log["gamma_ref_rad"] = metrics.reference_response(log.time_s, log.gamma_cmd_rad, kg, y0=g0)
        log["psi_ref_rad"] = metrics.reference_response(log.time_s, log.psi_cmd_rad, kp, y0=p0)
        log["h_ref_ft"] = metrics.altitude_reference_ft(log.time_s, log.gamma_ref_rad, log.vt_fps,
                                                        float(log.h_ft.iloc[0]))
    else:
        for c in ("gamma_ref_rad", "psi_ref_rad", "h_ref_ft"):
            log[c] = []
    return log


def summary(log: pd.DataFrame, reason: str) -> dict:
    """The issue's figures: ``gamma_per_bank``, ``altitude_dev_ft``, ``max_abs_beta_deg``, ``gamma_dev_deg``,
    ``psi_dev_deg``, against the references of :func:`add_references` (the host's metrics)."""
    out = metrics.summarize(log, log.gamma_ref_rad.to_numpy(), log.psi_ref_rad.to_numpy(),
                            completed=reason == "completed", stop_reason=reason)
    out["altitude_dev_ft"] = float(np.max(np.abs(log.h_ft - log.h_ref_ft))) if len(log) else 0.0
    out["max_abs_rudder"] = float(np.max(np.abs(log.rudder_rad))) if len(log) else 0.0
    return out


def run(aircraft: RealAircraft, law: DirectAutopilot, name: str, dt_s: float = DT_S) -> dict:
    """Fly one named profile; for ``3c`` also 3a and 3b and the superposition deviation per channel (deg)."""
    prof = profile(name, law.gV)
    log, reason = fly(aircraft, law, prof, dt_s)
    out = summary(add_references(log, law), reason)
    if name == "3c":
        parts = [fly(aircraft, law, profile(p, law.gV), dt_s)[0] for p in ("3a", "3b")]
        out["superposition_dev_deg"] = metrics.superposition_dev_deg(log, parts)
    out["log"] = log
    return out


def degrees(x_rad: float) -> float:
    return x_rad * DEG_PER_RAD
