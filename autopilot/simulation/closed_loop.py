"""Fixed-step RK4 integration of plant + controller state, with per-step logging and stop conditions.

Why fixed-step RK4 at 1/120 s (default): it mirrors the JSBSim host's frame, lands exactly on every breakpoint of the
command profiles (whole seconds), and is accurate to far better than the figures asked for: the fastest closed-loop
modes of the study (the beta-hold rudder's yaw-rate mode, ``N_r + N_dr (1 + Y_r) / Y_dr``, and the q/delta_e
internal mode near 17 rad/s) have ``|lambda| dt`` well inside RK4's stability region; halving dt changes the summary
figures by less than 1e-6 deg (pinned in the tests). The controller state (elevator integrator, w1) is integrated
with the plant in the same RK4 step, so the continuous-time law of the paper is simulated as a continuous law.

A run that diverges (non-finite state, |beta| or |alpha| beyond limits) or reaches the zero-g singularity stops with
a reason and keeps what was logged.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd

from autopilot.errors import FlightStopped, UserInputError
from autopilot.laws.paper.two_loop import ControlOutput, PaperAutopilot
from autopilot.scenarios.paper_profiles import Profile

DEFAULT_DT_S: float = 1.0 / 120.0
LIMITS_RAD: dict[str, float] = {"beta_rad": math.radians(45.0), "alpha_rad": math.radians(30.0)}
"""Divergence limits on the real aircraft's perturbation states."""

OUTPUT_COLUMNS: tuple[tuple[str, str], ...] = (
    ("elevator_rad", "elevator_rad"), ("aileron_rad", "aileron_rad"), ("rudder_rad", "rudder_rad"),
    ("elevator_rate_rad_s", "elevator_rate_rad_s"), ("w1_rad_s2", "w1_rad_s2"), ("w2_rad_s2", "w2_rad_s2"),
    ("w3_rad_s3", "w3_rad_s3"), ("w2_unlimited_rad_s2", "w2_unlimited_rad_s2"),
    ("w3_unlimited_rad_s3", "w3_unlimited_rad_s3"), ("n_rad_s", "n_rad_s"), ("guard_active", "guard_active"),
)
"""Log column -> :class:`ControlOutput` field, declared once."""


@dataclass(frozen=True)
class SimulationResult:
    """A run: its log (``time_s`` plus unit-suffixed columns), whether it completed, and why it stopped."""

    log: pd.DataFrame
    completed: bool
    stop_reason: str


def _check(names: tuple[str, ...], x: tuple[float, ...]) -> str | None:
    for name, v in zip(names, x):
        if not math.isfinite(v):
            return f"diverged: {name} is not finite"
        lim = LIMITS_RAD.get(name)
        if lim is not None and abs(v) > lim:
            return f"diverged: |{name}| = {math.degrees(abs(v)):.1f} deg > {math.degrees(lim):.0f} deg"
    return None


def _rk4(f: Callable, t: float, x: tuple[float, ...], h: float):
    k1, out = f(t, x)
    k2, _ = f(t + 0.5 * h, tuple(a + 0.5 * h * b for a, b in zip(x, k1)))
    k3, _ = f(t + 0.5 * h, tuple(a + 0.5 * h * b for a, b in zip(x, k2)))
    k4, _ = f(t + h, tuple(a + h * b for a, b in zip(x, k3)))
    return tuple(a + h / 6.0 * (b + 2.0 * c + 2.0 * d + e) for a, b, c, d, e in zip(x, k1, k2, k3, k4)), out


def closed_loop_rhs(plant, autopilot: PaperAutopilot, gamma_cmd: Callable[[float], float],
                    psi_cmd: Callable[[float], float]) -> Callable:
    """``f(t, x) -> (x_dot, ControlOutput)`` of plant + controller, ``x`` = plant state then controller state."""
    n_p = len(plant.state_names)

    def f(t: float, x: tuple[float, ...]) -> tuple[tuple[float, ...], ControlOutput]:
        xp, xc = x[:n_p], x[n_p:]
        de = autopilot.elevator_position(xc, plant.q_rad_s(xp))
        snap = plant.snapshot(xp, de)
        out = autopilot.step(snap, xc, gamma_cmd(t), psi_cmd(t))
        return tuple(plant.derivatives(xp, out)) + out.state_dot, out

    return f


def closed_loop_linearization(plant, autopilot: PaperAutopilot, eps: float = 1e-6) -> np.ndarray:
    """Eigenvalues (1/s) of the closed loop (plant + controller state) linearized at trim with zero commands."""
    zero = lambda t: 0.0  # noqa: E731
    f = closed_loop_rhs(plant, autopilot, zero, zero)
    x0 = tuple(plant.initial_state()) + autopilot.initial_state()
    n = len(x0)
    J = np.zeros((n, n))
    for j in range(n):
        xp, xm = list(x0), list(x0)
        xp[j] += eps
        xm[j] -= eps
        J[:, j] = (np.array(f(0.0, tuple(xp))[0]) - np.array(f(0.0, tuple(xm))[0])) / (2.0 * eps)
    return np.linalg.eigvals(J)


def simulate(plant, autopilot: PaperAutopilot, profile: Profile, dt_s: float = DEFAULT_DT_S,
             initial_state: tuple[float, ...] | None = None) -> SimulationResult:
    """Fly ``profile`` (a closed-loop one) with ``autopilot`` on ``plant``.

    Parameters
    ----------
    plant : RealPlant or IdealPlant
    autopilot : PaperAutopilot
    profile : Profile
        Commands ``gamma_cmd_rad(t)``, ``psi_cmd_rad(t)``.
    dt_s : float
        Fixed step, s.
    initial_state : tuple of float, optional
        Plant state then controller state (default: trim, controller at rest).
    """
    if not profile.closed_loop:
        raise UserInputError(f"profile {profile.name!r} is open loop; use simulate_open_loop")
    if not 0.0 < dt_s <= 0.1:
        raise UserInputError(f"time step {dt_s!r} s out of range; allowed: 0 < dt <= 0.1")
    n_p = len(plant.state_names)
    names = tuple(plant.state_names) + tuple(autopilot.state_names)
    gcmd, pcmd = profile.gamma_cmd_rad, profile.psi_cmd_rad
    f = closed_loop_rhs(plant, autopilot, gcmd, pcmd)
    x = tuple(plant.initial_state()) + autopilot.initial_state() if initial_state is None else tuple(initial_state)
    if len(x) != len(names):
        raise UserInputError(f"initial state has {len(x)} entries; expected {len(names)}: {', '.join(names)}")
    out_cols = tuple((c, f_) for c, f_ in OUTPUT_COLUMNS if c not in names)  # w1 is controller state for Eq. 29
    steps = int(round(profile.duration_s / dt_s))
    rows: list[tuple] = []
    reason = "completed"
    completed = True
    for k in range(steps + 1):
        t = k * dt_s
        try:
            if k < steps:
                x_next, out = _rk4(f, t, x, dt_s)
            else:
                _, out = f(t, x)
        except FlightStopped as exc:
            reason, completed = exc.reason, False
            break
        q_w = plant.snapshot(x[:n_p], out.elevator_rad).q_w_rad_s
        rows.append((t,) + x + (q_w, gcmd(t), pcmd(t)) + tuple(getattr(out, f_) for _c, f_ in out_cols))
        if k == steps:
            break
        bad = _check(names, x_next)
        if bad:
            reason, completed = f"{bad} at t = {t + dt_s:.3f} s", False
            break
        x = x_next
    cols = (("time_s",) + names + ("q_w_meas_rad_s", "gamma_cmd_rad", "psi_cmd_rad")
            + tuple(c for c, _f in out_cols))
    log = pd.DataFrame(rows, columns=list(cols))
    if "q_w_rad_s" not in log.columns:
        log = log.rename(columns={"q_w_meas_rad_s": "q_w_rad_s"})
    else:
        log = log.drop(columns=["q_w_meas_rad_s"])
    return SimulationResult(log=log, completed=completed, stop_reason=reason)


def simulate_open_loop(plant, profile: Profile, dt_s: float = DEFAULT_DT_S) -> SimulationResult:
    """Fly the real aircraft open loop (Fig. 2): elevator and rudder at trim, aileron from ``profile.aileron_pulse``."""
    if profile.aileron_pulse is None:
        raise UserInputError(f"profile {profile.name!r} has no aileron pulse")
    pulse = profile.aileron_pulse
    names = tuple(plant.state_names)

    def f(t: float, x: tuple[float, ...]):
        u = (0.0, pulse(t), 0.0)
        return tuple(plant.surfaces_derivatives(x, u)), u

    x = tuple(plant.initial_state())
    steps = int(round(profile.duration_s / dt_s))
    rows = []
    reason, completed = "completed", True
    for k in range(steps + 1):
        t = k * dt_s
        u = (0.0, pulse(t), 0.0)
        rows.append((t,) + x + (plant.aircraft.q_w(x, 0.0),) + u)
        if k == steps:
            break
        x_next, _ = _rk4(f, t, x, dt_s)
        bad = _check(names, x_next)
        if bad:
            reason, completed = f"{bad} at t = {t + dt_s:.3f} s", False
            break
        x = x_next
    cols = ("time_s",) + names + ("q_w_rad_s", "elevator_rad", "aileron_rad", "rudder_rad")
    return SimulationResult(log=pd.DataFrame(rows, columns=list(cols)), completed=completed, stop_reason=reason)
