"""Check identified derivatives against the simulator: fly a small input from trim in JSBSim and in the linear
model of Eqs. A1 built from the derivatives, and compare.

The linear model is driven by the surface deflections JSBSim actually produced (read back each step, so actuator
rate limits and surface gains are part of the input, not of the model), applied one step late: JSBSim's ``run()`` integrates first, with the
accelerations of the previous frame, then runs the FCS and the aerodynamics, so a surface moved in frame k acts on
the state from frame k+1 (8.3 ms at 120 Hz; ignoring it costs about 6 % of the q peak on the c172p's fast short
period).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from autopilot.conventions import DEG_PER_RAD
from autopilot.errors import UserInputError
from autopilot.host.jsbsim_adapter import FDM
from autopilot.identification.identify import IdentifiedPoint
from autopilot.identification.mapping import paper_linear_model

MANEUVERS: tuple[str, ...] = ("aileron_pulse", "elevator_doublet")
SIGNALS: tuple[str, ...] = ("alpha_rad", "q_rad_s", "beta_rad", "p_rad_s", "r_rad_s", "phi_rad")


@dataclass(frozen=True)
class Comparison:
    """JSBSim and linear-model histories of one maneuver (deviations from trim).

    Attributes
    ----------
    t_s : ndarray
        Time after the start of the input, s.
    jsbsim, linear : dict of ndarray
        Deviations from trim of :data:`SIGNALS` (rad, rad/s).
    errors : dict of float
        ``max |linear - jsbsim| / max |jsbsim|`` over the window, per signal (fraction of the peak).
    """

    maneuver: str
    t_s: np.ndarray
    jsbsim: dict[str, np.ndarray]
    linear: dict[str, np.ndarray]
    errors: dict[str, float]


def compare(point: IdentifiedPoint, fdm: FDM, maneuver: str, amplitude_norm: float = 0.05,
            duration_s: float = 2.0, width_s: float = 0.5, alpha_q_coefficient: float | None = None,
            discretization: str = "jsbsim") -> Comparison:
    """Fly ``maneuver`` from ``point``'s trim in JSBSim and in the paper's linear model; compare over ``duration_s``.

    Parameters
    ----------
    point : IdentifiedPoint
        The identification to check (its aircraft must be the one ``fdm`` has loaded).
    maneuver : {"aileron_pulse", "elevator_doublet"}
        Aileron command ``+amplitude`` for ``width_s``; or elevator ``+amplitude`` for ``width_s`` then
        ``-amplitude`` for ``width_s``; zero afterwards (commands in ``fcs/*-cmd-norm``, added to the trim value).
    alpha_q_coefficient : float or None
        q coefficient of the alpha row of the linear model (None: the identified one; 1.0: the paper's A1b).
    discretization : {"jsbsim", "exact"}
        How the linear model is stepped at the FDM's dt: ``"jsbsim"`` forward Euler with the input one frame
        late, as JSBSim frames its default integrators (rectangular Euler for the body rates), so the comparison
        sees the derivatives and not the simulator's integration error; ``"exact"`` the zero-order-hold
        solution (matrix exponential), input one frame late.
    """
    if discretization not in ("jsbsim", "exact"):
        raise UserInputError(f"discretization {discretization!r} unknown; allowed: jsbsim, exact")
    if maneuver not in MANEUVERS:
        raise UserInputError(f"maneuver {maneuver!r} unknown; allowed: {', '.join(MANEUVERS)}")
    t = point.trim
    fdm.trim(t.altitude_ft, t.speed_kcas, t.gamma_rad * DEG_PER_RAD)
    dt = fdm.dt_s
    n = int(round(duration_s / dt))
    cq = point.alpha_q_coefficient if alpha_q_coefficient is None else alpha_q_coefficient
    A, B, _, _ = paper_linear_model(point.derivatives, cq)
    if discretization == "exact":
        Phi = expm(np.block([[A, B], [np.zeros((3, 9))]]) * dt)
        Ad, Bd = Phi[:6, :6], Phi[:6, 6:]
    else:
        Ad, Bd = np.eye(6) + dt * A, dt * B
    s = fdm.config.surfaces
    axes = ("elevator", "aileron", "rudder")
    pos = [fdm.node(s[a].position_rad or s[a].command) for a in axes]
    # where the model has no deflection in rad the law's unit is the command times the position gain at trim (the
    # host's conversion, autopilot.conventions): not one surface's position, which may kink where the roll moment
    # does not (T38: left aileron 0.739 / 0.986 per command, the differential 0.862 / 0.813)
    unit_per_cmd = np.array([point.surface_gains[a] if s[a].position_rad is None else 1.0 for a in axes])
    cmd0 = {a: fdm.get(s[a].command) for a in ("elevator", "aileron")}  # trim may sit in the commands
    u0 = np.array([p.get_double_value() for p in pos])
    x0 = fdm.state()
    ref = np.array([x0.alpha_rad, x0.q_rad_s, x0.beta_rad, x0.p_rad_s, x0.r_rad_s, x0.phi_rad])
    js = np.zeros((n + 1, 6))
    lin = np.zeros((n + 1, 6))
    x = np.zeros(6)
    k_w = int(round(width_s / dt))
    u_prev = np.zeros(3)
    for k in range(n):
        c = 0.0
        if maneuver == "aileron_pulse":
            c = amplitude_norm if k < k_w else 0.0
            fdm.command(aileron_norm=cmd0["aileron"] + c)
        else:
            c = amplitude_norm if k < k_w else (-amplitude_norm if k < 2 * k_w else 0.0)
            fdm.command(elevator_norm=cmd0["elevator"] + c)
        fdm.step()
        u = (np.array([p.get_double_value() for p in pos]) - u0) * unit_per_cmd
        x = Ad @ x + Bd @ u_prev  # JSBSim integrates with the previous frame's accelerations: one step late
        u_prev = u
        st = fdm.state()
        js[k + 1] = np.array([st.alpha_rad, st.q_rad_s, st.beta_rad, st.p_rad_s, st.r_rad_s, st.phi_rad]) - ref
        lin[k + 1] = x
    fdm.command(elevator_norm=cmd0["elevator"], aileron_norm=cmd0["aileron"])
    errs = {}
    for i, name in enumerate(SIGNALS):
        peak = float(np.max(np.abs(js[:, i])))
        errs[name] = float(np.max(np.abs(lin[:, i] - js[:, i])) / peak) if peak > 0 else float("inf")
    tt = np.arange(n + 1) * dt
    return Comparison(maneuver, tt, {k: js[:, i] for i, k in enumerate(SIGNALS)},
                      {k: lin[:, i] for i, k in enumerate(SIGNALS)}, errs)
