"""The closed loop at trim as a linear discrete-time system: JSBSim's airframe and the law, both linearized there.

**Plant.** At the host's trim (the one :func:`autopilot.host.flight.prepare` leaves, commands folded) the airframe
is linearized by central differences through JSBSim's initial condition, with the machinery of the identification
tool (:mod:`autopilot.identification.fast`: each evaluation places the aircraft at a perturbed state and runs the
models with integration suspended so that ``aero/alphadot-rad_sec`` settles), extended by the heading (the law
reads the ground track) and by the snapshot the law reads (:data:`SNAPSHOT_NAMES`, read from the very properties
the host reads, :data:`autopilot.host.flight.SIGNAL_PATHS`): ``x_dot = A x + B u``, ``s = C x + D u`` with
states :data:`PLANT_STATES` and inputs :data:`ACTUATORS` in the law's units (surface rad, or normalized position
on the T38, through the host's surface gains at trim; throttle 0..1 to every engine, at the host's throttle inputs
``FDM.throttle_paths``). Actuators: the configured aircraft's surface paths have no lag; the f16's rate limiters
pass a small signal in one frame (their small-signal gain is 1), which is what the trim-flagged control columns
measure. Where the throttle moves nothing with the engine held at trim (the c172p: its propeller RPM is a state
of its own), the engine's lag is measured by a flown throttle step and carried as a plant state
(:func:`engine_lag`); the jets' thrust follows the throttle within a frame.

**Law.** The host's law (built by :func:`autopilot.host.wiring.prepare`, exactly as ``autopilot fly`` does)
is a pure ``step(snapshot, state, gamma_cmd, psi_cmd) -> (outputs, state_dot)``; its Jacobians with respect to
snapshot, controller state and commands come from central differences about the trim snapshot and
``law.initial_state()``.

**Sampling as flown** (:func:`autopilot.host.flight.fly`; modelled, not approximated by a continuous loop): at
frame k the host reads the snapshot, evaluates the law, writes the commands, integrates the controller state by
forward Euler (``x_c += dt x_c_dot``) and runs the FDM ``controller_every`` steps with the commands held. Each
FDM step is JSBSim's own, linearized (:func:`fdm_step_matrices`): the state is integrated first, with the
derivatives of the previous run (so a command acts one FDM step later), by the integrators JSBSim is set to
(rectangular Euler for body rates and attitude, Adams-Bashforth 2 for the velocity, 3 for the position); the
snapshot after a step is that state (measured: theta = gamma + alpha to 1e-15 in one frame), except JSBSim's
``alpha_dot`` and ``beta_dot``, which are the previous step's derivatives. So the loop is discrete at the
controller frame ``dt`` with the frame's delays as flown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from autopilot.errors import UserInputError
from autopilot.host.flight import SIGNAL_PATHS, Host
from autopilot.identification.fast import Evaluator
from autopilot.laws.interface import SNAPSHOT_NAMES

PLANT_STATES: tuple[str, ...] = ("vt_fps", "alpha_rad", "theta_rad", "q_rad_s", "beta_rad", "phi_rad", "p_rad_s",
                                 "r_rad_s", "h_ft", "psi_rad")
"""States of the linearized airframe (``psi_rad``: Euler heading)."""

ACTUATORS: tuple[str, ...] = ("elevator", "aileron", "rudder", "throttle")
"""Actuator inputs, in the order of the law's first four outputs."""

DERIVATIVE_SIGNALS: tuple[str, ...] = ("alpha_dot_rad_s", "beta_dot_rad_s")
"""Snapshot signals JSBSim computes from the last FDM step's accelerations (one FDM step old)."""

_WRAPPED = ("psi_rad",)


def _wrap(v: np.ndarray) -> np.ndarray:
    return (v + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class PlantModel:
    """``x_dot = A x + B u``, ``s = C x + D u`` at trim (states :data:`PLANT_STATES`, inputs :data:`ACTUATORS` in
    the law's units, outputs :data:`SNAPSHOT_NAMES`); ``s0`` the trim snapshot (ground track unwrapped about the
    flight's heading, as the host does)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    s0: np.ndarray
    dt_fdm_s: float
    integrators: dict[str, int]
    """JSBSim's integrator codes (``simulation/integrator/<key>``), see :data:`_AB`."""
    state_names: tuple[str, ...] = PLANT_STATES
    """:data:`PLANT_STATES`, plus ``thrust_lbf`` where the engine has a lag of its own (:func:`engine_lag`)."""
    engine: dict | None = None
    """The engine lag where it is modelled: ``tau_s``, ``thrust_lbf_per_norm``, ``fit_rms_lbf``."""


@dataclass(frozen=True)
class LawModel:
    """The law's Jacobians at trim: ``x_c_dot = Ac x_c + Bc s + Br r``, ``u = Cc x_c + Dc s + Dr r`` with
    ``r = (gamma_cmd_rad, psi_cmd_rad)``; ``u`` the first four outputs (:data:`ACTUATORS`)."""

    Ac: np.ndarray
    Bc: np.ndarray
    Br: np.ndarray
    Cc: np.ndarray
    Dc: np.ndarray
    Dr: np.ndarray
    x0: tuple[float, ...]
    u0: np.ndarray
    x_dot0: np.ndarray
    state_names: tuple[str, ...]


def linearize_plant(host: Host, dv_fps: float = 0.5, dangle_rad: float = 1e-3, drate_rad_s: float = 1e-3,
                    dh_ft: float = 20.0, du_norm: float = 0.01, n_iter: int = 3) -> PlantModel:
    """Central differences of the airframe and the law's snapshot at the host's trim (module docstring).

    The steps are those of :func:`autopilot.identification.fast.linearize_central`; the heading half-step is
    ``dangle_rad``. The FDM is put back at the trim state with its commands, dt and integration restored.
    """
    fdm = host.fdm
    raw = fdm.raw
    ev = Evaluator(fdm, n_iter)
    ynodes = [fdm.node(SIGNAL_PATHS[n]) for n in SNAPSHOT_NAMES]
    psi_node, psidot_node = fdm.node("attitude/psi-rad"), fdm.node("velocities/psidot-rad_sec")
    i_psi_s = SNAPSHOT_NAMES.index("psi_rad")
    psi0 = psi_node.get_double_value()
    c0 = np.append(ev.ic_now(), psi0)

    def evaluate(c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        ev.psi_ic.set_double_value(float(c[9]))
        x, f = ev.at_ic(c[:9])
        return read(x, f)

    def read(x, f):
        X = np.append(x, psi_node.get_double_value())
        F = np.append(f, psidot_node.get_double_value())
        Y = np.array([n.get_double_value() for n in ynodes])
        return X, F, Y

    from autopilot.host.jsbsim_adapter import quiet_stdout

    steps = np.array([dv_fps] * 3 + [dangle_rad] * 2 + [drate_rad_s] * 3 + [dh_ft] + [dangle_rad])
    n, ny = len(PLANT_STATES), len(SNAPSHOT_NAMES)
    dX, dF, dY = np.zeros((n, n)), np.zeros((n, n)), np.zeros((ny, n))
    cmd_nodes = [[fdm.node(fdm.config.surfaces[a].command)] for a in ACTUATORS[:3]]
    # the throttle the host writes (FDM.throttle_paths: the p51d's is its manifold-pressure governor's input; its
    # fcs/throttle-cmd-norm, perturbed before, is overwritten by that governor and moved nothing)
    cmd_nodes.append([fdm.node(p) for p in fdm.throttle_paths])
    B, D = np.zeros((n, 4)), np.zeros((ny, 4))
    with quiet_stdout():
        try:
            X0, _, Y0 = evaluate(c0)
            for j in range(n):
                cp = c0.copy()
                cp[j] += steps[j]
                xp, fp, yp = evaluate(cp)
                cp[j] -= 2 * steps[j]
                xm, fm, ym = evaluate(cp)
                dX[:, j], dF[:, j], dY[:, j] = xp - xm, fp - fm, yp - ym
            dX[9] = _wrap(dX[9])
            dY[i_psi_s] = _wrap(dY[i_psi_s])
            A = np.linalg.solve(dX.T, dF.T).T
            C = np.linalg.solve(dX.T, dY.T).T
            evaluate(c0)
            raw.set_trim_status(True)
            try:
                for j, nodes in enumerate(cmd_nodes):
                    base = [nd.get_double_value() for nd in nodes]
                    res = []
                    for sign in (1.0, -1.0):
                        for nd, b in zip(nodes, base):
                            nd.set_double_value(b + sign * du_norm)
                        ev.settle()
                        res.append(read(*ev.read()))
                    for nd, b in zip(nodes, base):
                        nd.set_double_value(b)
                    B[:, j] = (res[0][1] - res[1][1]) / (2 * du_norm)
                    dy = res[0][2] - res[1][2]
                    dy[i_psi_s] = _wrap(dy[i_psi_s])
                    D[:, j] = dy / (2 * du_norm)
            finally:
                raw.set_trim_status(False)
        finally:
            evaluate(c0)
            ev.settle()
            fdm.set_dt(fdm.dt_s)
    # law units: surface rad (or normalized position) per command norm is the host's surface gain
    scale = np.array([1.0 / host.surface_gains[a] for a in ACTUATORS[:3]] + [1.0])
    B, D = B * scale, D * scale
    s0 = Y0.copy()
    psi_h = host.plan.heading_deg * math.pi / 180.0
    s0[i_psi_s] = psi_h + float(_wrap(np.array(Y0[i_psi_s] - psi_h)))
    names, engine = PLANT_STATES, None
    if np.max(np.abs(B[:, 3])) < 1e-9:
        # the throttle moves nothing with the engine held at trim (the c172p's propeller RPM is a state of its
        # own): measure the lag from a flown step and carry the thrust as a plant state
        with quiet_stdout():
            try:
                b_T, k_T, tau, rms = engine_lag(fdm, lambda: read(*ev.read())[:2], A, lambda: evaluate(c0))
            finally:
                evaluate(c0)
                ev.settle()
                fdm.set_dt(fdm.dt_s)
        if not (k_T > 0.0 and rms <= ENGINE_FIT_TOL * k_T * ENGINE_STEP_NORM):
            # e.g. a governed turboprop: its thrust first falls after a throttle step (pc7, DHC6, fokker50, L410)
            raise UserInputError(f"the engine's response to a {ENGINE_STEP_NORM:g} throttle step is not a "
                                 f"first-order lag ({k_T:.4g} lbf per unit throttle, tau {tau:.3g} s, fit rms "
                                 f"{rms:.3g} lbf): no model of the throttle loop")
        n1 = n + 1
        A2 = np.zeros((n1, n1))
        A2[:n, :n], A2[:n, n], A2[n, n] = A, b_T, -1.0 / tau
        B = np.vstack([B, np.zeros((1, 4))])
        B[n, 3] = k_T / tau
        C = np.hstack([C, np.zeros((ny, 1))])
        for nm, st in zip(DERIVATIVE_SIGNALS, ("alpha_rad", "beta_rad")):
            C[SNAPSHOT_NAMES.index(nm), n] = b_T[PLANT_STATES.index(st)]
        A, names = A2, PLANT_STATES + ("thrust_lbf",)
        engine = {"tau_s": tau, "thrust_lbf_per_norm": k_T, "fit_rms_lbf": rms}
    integ = {k: int(round(fdm.get(f"simulation/integrator/{k}"))) for k in _INTEGRATED_BY}
    for k, code in integ.items():
        if code not in _AB:
            raise UserInputError(f"JSBSim integrator simulation/integrator/{k} = {code}; the margins model "
                                 f"knows the explicit ones: {', '.join(str(c) for c in _AB)}")
    return PlantModel(A=A, B=B, C=C, D=D, s0=s0, dt_fdm_s=fdm.dt_s, integrators=integ, state_names=names,
                      engine=engine)


ENGINE_STEP_NORM = 0.02
"""The throttle step of :func:`engine_lag`."""

ENGINE_FIT_TOL = 0.5
"""A first-order engine lag is used only if its fit's rms is at most this fraction of the step's thrust change
(and the thrust rises with the throttle); otherwise :func:`linearize_plant` refuses (no throttle-loop model)."""


def engine_lag(fdm, read, A: np.ndarray, at_trim, du_norm: float = ENGINE_STEP_NORM,
               duration_s: float = 5.0) -> tuple[np.ndarray, float, float, float]:
    """The engine's small-signal response to the throttle, measured by a flown step from trim.

    The throttle of every engine is raised by ``du_norm`` for ``duration_s`` (airframe free); the summed
    ``propulsion/engine[i]/thrust-lbs`` is fitted with ``dT = k du (1 - exp(-t / tau))`` (``k`` by least squares
    on a grid of ``tau``), and the airframe's derivative vector, less what the measured state deviation explains
    (``A dx``), is regressed on ``dT``: ``b_T`` per lbf. Returns ``(b_T, k lbf per unit, tau s, rms lbf)``.
    The FDM is left displaced (the caller puts it back at trim).
    """
    raw = fdm.raw
    at_trim()
    fdm.set_dt(fdm.dt_s)
    thrust = [fdm.node(f"propulsion/engine[{i}]/thrust-lbs") for i in range(fdm.n_engines)]
    thr = [fdm.node(p) for p in fdm.throttle_paths]  # the host's throttle input, as linearize_plant's
    base = [nd.get_double_value() for nd in thr]
    x0, f0 = read()
    t0 = sum(nd.get_double_value() for nd in thrust)
    steps = int(round(duration_s / fdm.dt_s))
    dT, res = np.zeros(steps), np.zeros((steps, len(x0)))
    try:
        for nd, b in zip(thr, base):
            nd.set_double_value(b + du_norm)
        for k in range(steps):
            raw.run()
            x, f = read()
            dT[k] = sum(nd.get_double_value() for nd in thrust) - t0
            res[k] = f - f0 - A @ (x - x0)
    finally:
        for nd, b in zip(thr, base):
            nd.set_double_value(b)
    t = (np.arange(steps) + 1) * fdm.dt_s
    best = None
    for tau in np.geomspace(0.02, 20.0, 400):
        h = 1.0 - np.exp(-t / tau)
        k = float(h @ dT / (h @ h))
        rms = float(np.sqrt(np.mean((dT - k * h) ** 2)))
        if best is None or rms < best[0]:
            best = (rms, k / du_norm, float(tau))
    use = t > 0.2
    b_T = res[use].T @ dT[use] / float(dT[use] @ dT[use])
    return b_T, best[1], best[2], best[0]


def _step_steps(v: np.ndarray, rel: float, floor: float) -> np.ndarray:
    return np.maximum(np.abs(v) * rel, floor)


def linearize_law(law: Any, s0: np.ndarray, gamma_cmd_rad: float, psi_cmd_rad: float, rel: float = 1e-6,
                  floor: float = 1e-6) -> LawModel:
    """Jacobians of ``law.step`` (the first four outputs and the state derivative) by central differences about
    the trim snapshot ``s0`` and ``law.initial_state()``; step ``max(rel |v|, floor)`` per entry."""
    x0 = tuple(float(v) for v in law.initial_state())
    s0 = np.asarray(s0, dtype=float)
    nx, ns = len(x0), len(s0)

    def f(s, x, g, p):
        out, xd = law.step(tuple(float(v) for v in s), tuple(float(v) for v in x), float(g), float(p))
        return np.array(out[:4], dtype=float), np.array(xd, dtype=float)

    u0, xd0 = f(s0, x0, gamma_cmd_rad, psi_cmd_rad)
    Dc, Bc = np.zeros((4, ns)), np.zeros((nx, ns))
    Cc, Ac = np.zeros((4, nx)), np.zeros((nx, nx))
    Dr, Br = np.zeros((4, 2)), np.zeros((nx, 2))
    hs = _step_steps(s0, rel, floor)
    for j in range(ns):
        sp, sm = s0.copy(), s0.copy()
        sp[j] += hs[j]
        sm[j] -= hs[j]
        (up, xp), (um, xm) = f(sp, x0, gamma_cmd_rad, psi_cmd_rad), f(sm, x0, gamma_cmd_rad, psi_cmd_rad)
        Dc[:, j], Bc[:, j] = (up - um) / (2 * hs[j]), (xp - xm) / (2 * hs[j])
    xa = np.array(x0)
    hx = _step_steps(xa, rel, floor)
    for j in range(nx):
        xp_, xm_ = xa.copy(), xa.copy()
        xp_[j] += hx[j]
        xm_[j] -= hx[j]
        (up, xp), (um, xm) = f(s0, xp_, gamma_cmd_rad, psi_cmd_rad), f(s0, xm_, gamma_cmd_rad, psi_cmd_rad)
        Cc[:, j], Ac[:, j] = (up - um) / (2 * hx[j]), (xp - xm) / (2 * hx[j])
    r0 = (gamma_cmd_rad, psi_cmd_rad)
    for j in range(2):
        h = floor
        rp, rm = list(r0), list(r0)
        rp[j] += h
        rm[j] -= h
        (up, xp), (um, xm) = f(s0, x0, *rp), f(s0, x0, *rm)
        Dr[:, j], Br[:, j] = (up - um) / (2 * h), (xp - xm) / (2 * h)
    return LawModel(Ac=Ac, Bc=Bc, Br=Br, Cc=Cc, Dc=Dc, Dr=Dr, x0=x0, u0=u0, x_dot0=xd0,
                    state_names=tuple(law.state_names))


_AB: dict[int, tuple[float, ...]] = {1: (1.0,), 2: (0.5, 0.5), 3: (1.5, -0.5), 4: (23 / 12, -16 / 12, 5 / 12),
                                     5: (55 / 24, -59 / 24, 37 / 24, -9 / 24)}
"""Weights of ``f_k, f_{k-1}, ...`` of JSBSim's explicit integrators by their code (``simulation/integrator/*``):
1 rectangular Euler, 2 trapezoidal, 3-5 Adams-Bashforth 2-4."""

_INTEGRATED_BY: dict[str, tuple[str, ...]] = {
    "rate/rotational": ("q_rad_s", "p_rad_s", "r_rad_s"),
    "rate/translational": ("vt_fps", "alpha_rad", "beta_rad"),
    "position/rotational": ("theta_rad", "phi_rad", "psi_rad"),
    "position/translational": ("h_ft",),
}
"""Which integrator of JSBSim's Propagate carries each plant state (body rates; body velocity, hence Vt, alpha,
beta; the attitude quaternion; the position)."""


def _rotation_part(plant: PlantModel) -> np.ndarray:
    """``K``: the part of ``alpha_dot``, ``beta_dot`` that is the body's rotation, not a change of the velocity
    (``alpha_dot = q - (p cos(alpha) + r sin(alpha)) tan(beta) + ...``, ``beta_dot = p sin(alpha) - r cos(alpha)
    + ...``, linearized at trim, beta = 0). JSBSim integrates the velocity (in the inertial frame) and the attitude
    with different integrators, so alpha and beta follow the attitude's integrator for this part."""
    names = plant.state_names
    n = len(names)
    a0 = float(plant.s0[SNAPSHOT_NAMES.index("alpha_rad")])
    K = np.zeros((n, n))
    ia, ib = names.index("alpha_rad"), names.index("beta_rad")
    K[ia, names.index("q_rad_s")] = 1.0
    K[ib, names.index("p_rad_s")] = math.sin(a0)
    K[ib, names.index("r_rad_s")] = -math.cos(a0)
    return K


def fdm_step_matrices(plant: PlantModel) -> tuple[np.ndarray, np.ndarray, int]:
    """One FDM step as JSBSim takes it, linearized: ``w_{j+1} = M w_j + N u_j``.

    JSBSim's ``run()`` first integrates the state with the derivatives computed at the end of the previous run
    (:data:`_INTEGRATED_BY`, weights :data:`_AB`; alpha and beta split by :func:`_rotation_part`), then runs the
    FCS with the new commands and computes the new derivatives. Hence ``x_{j+1} = x_j + dt sum_i w_i f_{j-i}``
    with ``f_j = A x_j + B u_{j-1}``: a command acts on the state one FDM step later (measured: an elevator pulse
    first moves q two frames after it is written, alpha by 1.5 dt alpha_dot, the Adams-Bashforth 2 weight of the
    velocity). The derivative signals read after the run are the previous derivatives,
    ``d_{j+1} = C_d x_j + D_d u_{j-1}``.
    State ``w = [x, u_{j-1}, g_{j-1} .., r_{j-1} .., d]`` with ``g = f - K x`` and ``r = K x`` (``m - 1`` past
    values each, ``m`` the longest integrator history). Returns ``(M, N, m)``.
    """
    states = plant.state_names
    n = len(states)
    hist = max(len(_AB[plant.integrators.get(k, 1)]) for k in _INTEGRATED_BY)
    Wg = np.zeros((n, hist))
    Wg[:, 0] = 1.0  # states of no JSBSim integrator (the engine lag): rectangular Euler
    for key, names in _INTEGRATED_BY.items():
        w = _AB[plant.integrators.get(key, 1)]
        for name in names:
            Wg[states.index(name), :] = 0.0
            Wg[states.index(name), :len(w)] = w
    Wr = np.zeros((n, hist))
    wr = _AB[plant.integrators.get("position/rotational", 1)]
    for name in ("alpha_rad", "beta_rad"):
        Wr[states.index(name), :len(wr)] = wr
    K = _rotation_part(plant)
    idx_d = [SNAPSHOT_NAMES.index(nm) for nm in DERIVATIVE_SIGNALS]
    Cd, Dd = plant.C[idx_d], plant.D[idx_d]
    nd, m = len(idx_d), 4
    nh = hist - 1
    ix, iu, ig, ir = 0, n, n + m, n + m + nh * n
    i_d = ir + nh * n
    N_ = i_d + nd
    M = np.zeros((N_, N_))
    Nu = np.zeros((N_, m))
    dt = plant.dt_fdm_s
    Gx, Gu = plant.A - K, plant.B   # g_j = (A - K) x_j + B u_{j-1};  r_j = K x_j
    M[ix:ix + n, ix:ix + n] = np.eye(n) + dt * (Wg[:, [0]] * Gx + Wr[:, [0]] * K)
    M[ix:ix + n, iu:iu + m] = dt * Wg[:, [0]] * Gu
    for h in range(1, hist):
        M[ix:ix + n, ig + (h - 1) * n:ig + h * n] = dt * np.diag(Wg[:, h])
        M[ix:ix + n, ir + (h - 1) * n:ir + h * n] = dt * np.diag(Wr[:, h])
    Nu[iu:iu + m] = np.eye(m)
    if nh:
        M[ig:ig + n, ix:ix + n] = Gx
        M[ig:ig + n, iu:iu + m] = Gu
        M[ir:ir + n, ix:ix + n] = K
        for h in range(2, hist):
            for base in (ig, ir):
                M[base + (h - 1) * n:base + h * n, base + (h - 2) * n:base + (h - 1) * n] = np.eye(n)
    M[i_d:i_d + nd, ix:ix + n] = Cd
    M[i_d:i_d + nd, iu:iu + m] = Dd
    return M, Nu, hist


@dataclass(frozen=True)
class LoopAtTrim:
    """The loop at trim, discrete at the controller frame ``dt_s``, broken at the plant input.

    ``G``: ``z_{k+1} = Ag z_k + Bg v_k``, ``u_k = Cg z_k`` from the plant input ``v`` (:data:`ACTUATORS`) to the
    law's commands ``u`` (the loop closes with ``v = u``; the loop transfer at the plant input is ``L = -G``).
    ``Br``, ``Dr``: the commands ``r = (gamma_cmd, psi_cmd)`` into the state and into ``u``.
    State: plant (:data:`PLANT_STATES`), the command of the previous FDM step, the integrators' derivative
    history, the two derivative signals (:func:`fdm_step_matrices`), the controller state.
    """

    Ag: np.ndarray
    Bg: np.ndarray
    Cg: np.ndarray
    Br: np.ndarray
    Dr: np.ndarray
    dt_s: float
    plant: PlantModel
    law: LawModel
    law_name: str
    state_names: tuple[str, ...]
    snapshot_matrix: np.ndarray
    """``s_k = snapshot_matrix z_k`` (deviation of the snapshot from trim). States that influence nothing are
    dropped (:func:`_influential`)."""

    @property
    def A_closed(self) -> np.ndarray:
        """State matrix of the closed loop (``v = u``)."""
        return self.Ag + self.Bg @ self.Cg

    def closed_with(self, gains: np.ndarray | None = None) -> np.ndarray:
        """Closed-loop state matrix with the plant input ``v = diag(gains) u``."""
        if gains is None:
            return self.A_closed
        return self.Ag + self.Bg @ (np.diag(gains) @ self.Cg)

    def spectral_radius(self, gains: np.ndarray | None = None) -> float:
        return float(np.max(np.abs(np.linalg.eigvals(self.closed_with(gains)))))


def build_loop(plant: PlantModel, law: LawModel, controller_every: int, law_name: str = "") -> LoopAtTrim:
    """Interconnect the plant (:func:`fdm_step_matrices`, ``controller_every`` FDM steps per frame with the
    commands held) and the law (forward Euler at the frame) as the host flies them (module docstring)."""
    e = int(controller_every)
    dt = plant.dt_fdm_s * e
    M1, N1, hist = fdm_step_matrices(plant)
    M, Nu = np.eye(M1.shape[0]), np.zeros_like(N1)
    for _ in range(e):
        M, Nu = M1 @ M, M1 @ Nu + N1
    n = len(plant.state_names)
    idx_d = [SNAPSHOT_NAMES.index(nm) for nm in DERIVATIVE_SIGNALS]
    nd = len(idx_d)
    npl = M.shape[0]
    # snapshot s = Cs w: the plant state rows, the derivative signals from d
    Cs = np.zeros((len(SNAPSHOT_NAMES), npl))
    Cs[:, :n] = plant.C
    Cs[idx_d, :n] = 0.0
    for k, i in enumerate(idx_d):
        Cs[i, npl - nd + k] = 1.0
    nc = law.Ac.shape[0]
    N = npl + nc
    Ag = np.zeros((N, N))
    Ag[:npl, :npl] = M
    Ag[npl:, :npl] = dt * law.Bc @ Cs
    Ag[npl:, npl:] = np.eye(nc) + dt * law.Ac
    Bg = np.zeros((N, 4))
    Bg[:npl] = Nu
    Cg = np.hstack([law.Dc @ Cs, law.Cc])
    Br = np.zeros((N, 2))
    Br[npl:] = dt * law.Br
    ps = plant.state_names
    names = (ps + tuple(f"u_prev_{a}" for a in ACTUATORS)
             + tuple(f"{kind}{h}_{s}" for kind in ("g", "r") for h in range(1, hist) for s in ps)
             + tuple(f"{nm}_meas" for nm in DERIVATIVE_SIGNALS) + tuple(f"ctl_{nm}" for nm in law.state_names))
    keep = _influential(Ag, np.vstack([Cg, np.hstack([Cs, np.zeros((Cs.shape[0], nc))])]))
    Cs_full = np.hstack([Cs, np.zeros((Cs.shape[0], nc))])[:, keep]
    return LoopAtTrim(Ag=Ag[np.ix_(keep, keep)], Bg=Bg[keep], Cg=Cg[:, keep], Br=Br[keep], Dr=law.Dr, dt_s=dt,
                      plant=plant, law=law, law_name=law_name, state_names=tuple(names[k] for k in keep),
                      snapshot_matrix=Cs_full)


def _influential(A: np.ndarray, C: np.ndarray) -> list[int]:
    """States that reach another state or an output (``C``): the others (an integrator history the integrators
    do not use, a filter state the law does not read) change nothing in the loop and are dropped (exactly:
    they are unobservable and feed nothing)."""
    keep = list(range(A.shape[0]))
    while True:
        sub = A[np.ix_(keep, keep)].copy()
        np.fill_diagonal(sub, 0.0)
        used = [k for j, k in enumerate(keep) if np.any(sub[:, j] != 0.0) or np.any(C[:, k] != 0.0)]
        if len(used) == len(keep):
            return keep
        keep = used


def trim_snapshot_commands(host: Host) -> tuple[float, float]:
    """The commands the law gets at trim: the flight's initial gamma and psi commands (the host's profiles)."""
    plan = host.plan
    g, p = plan.gamma_profile_rad(), plan.psi_profile_rad()
    return float(g.values[0]), float(p.values[0])


def loop_at_trim(host: Host) -> LoopAtTrim:
    """:func:`linearize_plant`, :func:`linearize_law` and :func:`build_loop` for a prepared host."""
    plant = linearize_plant(host)
    g0, p0 = trim_snapshot_commands(host)
    law = linearize_law(host.law, plant.s0, g0, p0)
    return build_loop(plant, law, host.plan.controller_every, law_name(host.law))


def law_name(law: Any) -> str:
    """``"paper"`` (the two-loop law) or ``"direct"``, from the host's selection (else the class name)."""
    sel = getattr(law, "selection", None)
    if sel is not None:
        return sel.representation
    inner = getattr(law, "inner", law)  # behind guidance
    names = {"HostAutopilot": "paper", "HostDirectAutopilot": "direct"}
    return names.get(type(inner).__name__, type(inner).__name__)


def simulate(loop: LoopAtTrim, r: np.ndarray) -> np.ndarray:
    """The linear loop's snapshot deviations (frames x :data:`SNAPSHOT_NAMES`) for command deviations ``r``
    (frames x 2: gamma, psi, rad) from trim: ``z_{k+1} = Ag z_k + Bg u_k + Br r_k``, ``u_k = Cg z_k + Dr r_k``;
    row k is the snapshot the host reads at frame k (the frame's law evaluation uses ``r_k``)."""
    z = np.zeros(loop.Ag.shape[0])
    out = np.empty((len(r), loop.snapshot_matrix.shape[0]))
    for k, rk in enumerate(np.asarray(r, dtype=float)):
        out[k] = loop.snapshot_matrix @ z
        u = loop.Cg @ z + loop.Dr @ rk
        z = loop.Ag @ z + loop.Bg @ u + loop.Br @ rk
    return out
