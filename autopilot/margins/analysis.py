"""Stability margins of the loop at trim (:mod:`autopilot.margins.loop`), with python-control.

**One loop at a time** (MIL-F-9490D / SAE AS94900 practice): the loop is broken at one actuator input (elevator,
aileron, rudder, throttle) with the other three closed; ``L_i(z)`` is the return ratio there (negative-feedback
convention, ``1 + L_i = 0`` on the stability boundary). python-control's :func:`control.stability_margins` on the
frequency response of ``L_i`` (an FRD on a dense grid up to the Nyquist frequency of the controller frame) gives
every phase crossover (gain margins) and gain crossover (phase margins). Which gain changes destabilize is decided
by the closed loop itself: each candidate gain ``k`` (where ``k L_i`` reaches -1) is checked by the eigenvalues of
the closed loop with ``k`` in that loop, just beyond it; the gain margin is the nearest destabilizing gain above 1
(``gain_margin_db``) and below 1 (``gain_reduction_margin_db``, negative dB; ``-inf`` when the loop can be opened
without instability). ``delay_margin_s`` is ``min(PM_rad / w_c)`` over the gain crossovers.

**All loops at once**: the balanced disk margin of the 4x4 return ratio at the plant input
(:func:`control.disk_margins`, skew 0: simultaneous, independent gain and phase changes in every loop; its MIMO
form needs slycot), and the delay margin with the same delay in every loop: the smallest ``tau`` with
``det(I + exp(-j w tau) L(e^{j w dt})) = 0``, i.e. where an eigenvalue of ``L`` crosses the unit circle, at
``tau = ((arg(lambda) + pi) mod 2 pi) / w``; checked by the eigenvalues of the closed loop with that delay
(whole controller frames) in every actuator channel.

The controller is discrete (frame ``dt``): frequencies run up to ``pi / dt``; delay margins are in seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from autopilot.errors import UserInputError
from autopilot.margins.loop import ACTUATORS, LoopAtTrim

GROWTH_TOL_1_S = 1e-4
"""A closed-loop mode growing slower than this (1/s: doubling in ~2 h) counts as neutral, not unstable (the
heading and the law's unused filter states sit exactly on the unit circle)."""


def _control():
    try:
        import control  # noqa: PLC0415 - optional dependency
    except ImportError:
        raise UserInputError("autopilot margins needs python-control: pip install 'asseo-autopilot[control]'") \
            from None
    return control


def default_omega(dt_s: float, n: int = 400, w_min_rad_s: float = 1e-3) -> np.ndarray:
    """Log-spaced frequencies from ``w_min_rad_s`` to just below the Nyquist frequency ``pi / dt``."""
    return np.geomspace(w_min_rad_s, 0.999 * math.pi / dt_s, n)


def growth_rate_1_s(loop: LoopAtTrim, A: np.ndarray) -> float:
    """Largest growth rate ``ln|z| / dt`` of the discrete closed loop ``A`` (1/s)."""
    r = float(np.max(np.abs(np.linalg.eigvals(A))))
    return math.log(r) / loop.dt_s if r > 0 else -math.inf


def is_stable(loop: LoopAtTrim, A: np.ndarray) -> bool:
    return growth_rate_1_s(loop, A) < GROWTH_TOL_1_S


def loop_return_ratio(loop: LoopAtTrim, i: int):
    """``L_i`` (python-control ``StateSpace``, discrete): the return ratio at actuator ``i``, others closed."""
    ct = _control()
    J = [j for j in range(4) if j != i]
    A = loop.Ag + loop.Bg[:, J] @ loop.Cg[J]
    return ct.ss(A, loop.Bg[:, [i]], -loop.Cg[[i]], np.zeros((1, 1)), loop.dt_s)


def mimo_return_ratio(loop: LoopAtTrim):
    """The 4x4 return ratio at the plant input, ``L = -G``."""
    ct = _control()
    return ct.ss(loop.Ag, loop.Bg, -loop.Cg, np.zeros((4, 4)), loop.dt_s)


def _freqresp(loop: LoopAtTrim, Bc: np.ndarray, Cc: np.ndarray, A: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """``Cc (z I - A)^-1 Bc`` at ``z = exp(j w dt)`` for every ``w`` (shape ``(len(omega), p, m)``): batched
    solves on the Hessenberg form of ``A`` (the loop has repeated eigenvalues, so no eigendecomposition)."""
    from scipy.linalg import hessenberg

    H, Q = hessenberg(A, calc_q=True)
    QB, CQ = Q.T @ Bc, Cc @ Q
    z = np.exp(1j * omega * loop.dt_s)
    n = A.shape[0]
    out = np.empty((len(z), Cc.shape[0], Bc.shape[1]), dtype=complex)
    eye = np.eye(n)
    for a in range(0, len(z), 256):
        zz = z[a:a + 256]
        M = zz[:, None, None] * eye[None] - H[None]
        X = np.linalg.solve(M, np.broadcast_to(QB, (len(zz),) + QB.shape))
        out[a:a + 256] = CQ[None] @ X
    return out


@dataclass
class LoopMargins:
    """Margins with the loop broken at one actuator (others closed)."""

    actuator: str
    gain_margin_db: float
    gain_reduction_margin_db: float
    phase_margin_deg: float
    delay_margin_s: float
    gain_crossover_rad_s: list[float]
    phase_crossover_rad_s: list[float]
    phase_margins_deg: list[float]
    gain_margins_db: list[float]

    def as_dict(self) -> dict:
        return {"gain_margin_db": self.gain_margin_db, "gain_reduction_margin_db": self.gain_reduction_margin_db,
                "phase_margin_deg": self.phase_margin_deg, "delay_margin_s": self.delay_margin_s,
                "gain_crossover_rad_s": self.gain_crossover_rad_s,
                "phase_crossover_rad_s": self.phase_crossover_rad_s,
                "phase_margins_deg": self.phase_margins_deg, "gain_margins_db": self.gain_margins_db}


@dataclass
class Simultaneous:
    """All loops at once: balanced disk margin and the delay margin with the same delay in every loop."""

    disk_margin: float
    disk_gain_margin_db: float
    disk_phase_margin_deg: float
    disk_frequency_rad_s: float
    delay_margin_s: float
    delay_crossover_rad_s: float
    delay_margin_frames: int
    method: str

    def as_dict(self) -> dict:
        return {"disk_margin": self.disk_margin, "disk_gain_margin_db": self.disk_gain_margin_db,
                "disk_phase_margin_deg": self.disk_phase_margin_deg,
                "disk_frequency_rad_s": self.disk_frequency_rad_s, "delay_margin_s": self.delay_margin_s,
                "delay_crossover_rad_s": self.delay_crossover_rad_s,
                "delay_margin_frames": self.delay_margin_frames, "disk_method": self.method}


@dataclass
class Margins:
    """Margins at one condition, with the frequency responses for the plots."""

    loops: dict[str, LoopMargins]
    simultaneous: Simultaneous
    omega_rad_s: np.ndarray
    responses: dict[str, np.ndarray] = field(default_factory=dict)
    """``L_i(e^{j w dt})`` per actuator (complex, over ``omega_rad_s``)."""
    nominal_growth_1_s: float = 0.0

    def as_dict(self) -> dict:
        return {"loops": {k: v.as_dict() for k, v in self.loops.items()},
                "simultaneous": self.simultaneous.as_dict(), "nominal_growth_rate_1_s": self.nominal_growth_1_s}

    def worst(self) -> dict:
        """The smallest margins over the four loops (and which loop)."""
        gm = min(self.loops.values(), key=lambda m: min(m.gain_margin_db, -m.gain_reduction_margin_db))
        pm = min(self.loops.values(), key=lambda m: m.phase_margin_deg)
        dm = min(self.loops.values(), key=lambda m: m.delay_margin_s)
        return {"gain_margin_db": min(gm.gain_margin_db, -gm.gain_reduction_margin_db), "gain_loop": gm.actuator,
                "phase_margin_deg": pm.phase_margin_deg, "phase_loop": pm.actuator,
                "delay_margin_s": dm.delay_margin_s, "delay_loop": dm.actuator}


def _finite(v) -> list[float]:
    return [float(x) for x in np.atleast_1d(v) if np.isfinite(x)]


def _gain_interval(loop: LoopAtTrim, i: int, candidates: list[float]) -> tuple[float, float]:
    """Nearest destabilizing gains below and above 1 in loop ``i`` among the candidate gains (eigenvalue check
    just beyond each)."""
    def unstable(k: float) -> bool:
        g = np.ones(4)
        g[i] = k
        return not is_stable(loop, loop.closed_with(g))

    hi = math.inf
    for k in sorted(c for c in candidates if c > 1.0):
        if unstable(k * 1.01):
            hi = k
            break
    lo = 0.0
    for k in sorted((c for c in candidates if 0.0 < c < 1.0), reverse=True):
        if unstable(k * 0.99):
            lo = k
            break
    if lo == 0.0 and unstable(0.0):
        # opening the loop destabilizes, but no crossover was found on the grid: bisect on the closed loop
        a, b = 0.0, 1.0
        for _ in range(40):
            m = 0.5 * (a + b)
            a, b = (m, b) if unstable(m) else (a, m)
        lo = b
    return lo, hi


def loop_margins(loop: LoopAtTrim, i: int, omega: np.ndarray) -> tuple[LoopMargins, np.ndarray]:
    ct = _control()
    J = [j for j in range(4) if j != i]
    A = loop.Ag + loop.Bg[:, J] @ loop.Cg[J]
    resp = -_freqresp(loop, loop.Bg[:, [i]], loop.Cg[[i]], A, omega)[:, 0, 0]
    frd = ct.frd(resp, omega)
    gm, pm, _sm, wpc, wgc, _wms = ct.stability_margins(frd, returnall=True)
    gm, wpc = np.atleast_1d(gm), np.atleast_1d(wpc)
    pm, wgc = np.atleast_1d(pm), np.atleast_1d(wgc)
    # the DC point: a real negative L(0) is a crossover the FRD interpolation does not report
    cands = [float(g) for g in gm if np.isfinite(g) and g > 0]
    if resp[0].real < 0 and abs(resp[0].imag) < 1e-3 * abs(resp[0]):
        cands.append(1.0 / abs(resp[0]))
    # the Nyquist frequency (z = -1, where L is real): a crossover at the grid's end the FRD does not report
    l_nyq = -_freqresp(loop, loop.Bg[:, [i]], loop.Cg[[i]], A, np.array([math.pi / loop.dt_s]))[0, 0, 0]
    if l_nyq.real < 0:
        cands.append(1.0 / abs(l_nyq.real))
    lo, hi = _gain_interval(loop, i, cands)
    pms = [float(p) for p in pm if np.isfinite(p)]
    wgs = [float(w) for w, p in zip(wgc, pm) if np.isfinite(p)]
    if pms:
        k = int(np.argmin(np.abs(pms)))
        pm_min = pms[k]
        dms = [((p % 360.0) * math.pi / 180.0) / w for p, w in zip(pms, wgs) if w > 0]
        dm = min(dms) if dms else math.inf
    else:
        pm_min, dm = math.inf, math.inf
    return LoopMargins(actuator=ACTUATORS[i], gain_margin_db=20.0 * math.log10(hi) if math.isfinite(hi) else math.inf,
                       gain_reduction_margin_db=20.0 * math.log10(lo) if lo > 0 else -math.inf,
                       phase_margin_deg=pm_min, delay_margin_s=dm, gain_crossover_rad_s=wgs,
                       phase_crossover_rad_s=_finite([w for w, g in zip(wpc, gm) if np.isfinite(g)]),
                       phase_margins_deg=pms, gain_margins_db=[20.0 * math.log10(g) for g in cands]), resp


def delayed_closed_loop(loop: LoopAtTrim, frames: int) -> np.ndarray:
    """Closed-loop state matrix with ``frames`` controller frames of delay in every actuator channel."""
    if frames <= 0:
        return loop.A_closed
    N, m = loop.Ag.shape[0], 4
    n = N + m * frames
    A = np.zeros((n, n))
    A[:N, :N] = loop.Ag
    A[:N, N + m * (frames - 1):] = loop.Bg          # v_k = u_{k - frames}
    A[N:N + m, :N] = loop.Cg                        # line[0] = u_k
    for f in range(1, frames):
        A[N + m * f:N + m * (f + 1), N + m * (f - 1):N + m * f] = np.eye(m)
    return A


def _eigen_crossings(L_w: np.ndarray, omega: np.ndarray) -> list[tuple[float, float]]:
    """``(tau_s, w)`` where an eigenvalue locus of ``L`` crosses the unit circle (eigenvalues matched between
    neighbouring frequencies by nearest distance)."""
    prev = None
    out = []
    for k, Lk in enumerate(L_w):
        lam = np.linalg.eigvals(Lk)
        if prev is not None:
            used, matched = set(), np.empty_like(lam)
            for j, lp in enumerate(prev):
                d = [abs(l - lp) if q not in used else math.inf for q, l in enumerate(lam)]
                q = int(np.argmin(d))
                used.add(q)
                matched[j] = lam[q]
            lam = matched
            for lp, lc in zip(prev, lam):
                a, b = math.log(abs(lp) + 1e-300), math.log(abs(lc) + 1e-300)
                if (a > 0) != (b > 0):
                    f = a / (a - b)
                    w = math.exp(math.log(omega[k - 1]) + f * (math.log(omega[k]) - math.log(omega[k - 1])))
                    ph = np.angle(lp) + f * (((np.angle(lc) - np.angle(lp) + math.pi) % (2 * math.pi)) - math.pi)
                    out.append((((ph + math.pi) % (2 * math.pi)) / w, w))
        prev = lam
    return out


def _balanced_bound(M: np.ndarray, iterations: int = 8) -> np.ndarray:
    """``sigma_max(D M D^-1)`` per frequency with ``D`` from Osborne balancing (row and column norms equalized):
    an upper bound of the structured singular value for scalar complex blocks, close to the optimal D-scaled one;
    used only to locate the frequencies where the exact bound is computed."""
    d = np.ones(M.shape[:2])
    A = np.abs(M)
    for _ in range(iterations):
        B = A * d[:, :, None] / d[:, None, :]
        r = np.sqrt(np.sum(B * B, axis=2)) + 1e-300
        c = np.sqrt(np.sum(B * B, axis=1)) + 1e-300
        d = d * np.sqrt(c / r)
    Ms = M * d[:, :, None] / d[:, None, :]
    return np.linalg.norm(Ms, ord=2, axis=(1, 2))


def common_delay_margin(loop: LoopAtTrim, L_w: np.ndarray, omega: np.ndarray) -> tuple[float, float, int]:
    """The delay margin with the same delay in every loop, s, its crossover, rad/s, and the whole frames of delay
    the closed loop keeps stable (-1: no crossing): the eigenvalue loci of the 4 x 4 return ratio ``L_w`` crossing
    the unit circle, confirmed by the eigenvalues of the delayed closed loop (numpy only: the pole rule of
    :mod:`autopilot.margins.pole_rule` uses it without python-control)."""
    cross = _eigen_crossings(L_w, omega)
    if cross:
        tau, wc = min(cross)
    else:
        tau, wc = math.inf, math.nan
    frames = -1
    if math.isfinite(tau):
        # the closed loop with that delay in every channel, in whole frames: stable below, unstable above
        m = int(math.floor(tau / loop.dt_s + 1e-9))
        frames = m
        if not is_stable(loop, delayed_closed_loop(loop, m)):
            while m > 0 and not is_stable(loop, delayed_closed_loop(loop, m)):
                m -= 1
            frames = m
            tau = m * loop.dt_s
    return float(tau), float(wc), frames


def simultaneous_margins(loop: LoopAtTrim, omega: np.ndarray) -> Simultaneous:
    ct = _control()
    L_w = -_freqresp(loop, loop.Bg, loop.Cg, loop.Ag, omega)
    I = np.eye(4)
    S_w = np.linalg.inv(I[None] + L_w)
    try:
        from slycot import ab13md  # noqa: F401, PLC0415 - optional, for the structured (mu) bound
        # the mu bound (ab13md) costs 4-80 ms per frequency: located first by the balanced bound over the whole
        # grid, then computed by python-control on a fine grid about its highest peak (and a second within 10 %)
        L = mimo_return_ratio(loop)
        bal = _balanced_bound(S_w - 0.5 * I[None])
        peaks = [j for j in range(len(bal)) if bal[j] >= bal[max(j - 1, 0)] and bal[j] >= bal[min(j + 1, len(bal) - 1)]]
        peaks = sorted(peaks, key=lambda j: -bal[j])[:2]
        peaks = [j for j in peaks if bal[j] >= 0.9 * bal[peaks[0]]]  # a second peak only if it is close
        omega_d = np.unique(np.concatenate(
            [np.geomspace(omega[max(j - 2, 0)], omega[min(j + 2, len(omega) - 1)], 7) for j in peaks]))
        dm, dgm, dpm = ct.disk_margins(L, omega_d, skew=0.0, returnall=True)
        method = "python-control disk_margins (mu upper bound, slycot)"
    except ImportError:
        # unstructured: 1 / sigma_max(S - I/2) (a lower bound of the structured disk margin)
        dm = 1.0 / np.linalg.norm(S_w - 0.5 * I[None], ord=2, axis=(1, 2))
        dgm = 20 * np.log10((1 + dm / 2) / np.maximum(1 - dm / 2, 1e-300))
        dgm = np.where(dm >= 2, np.inf, dgm)
        dpm = np.degrees(2 * np.arctan(dm / 2))
        omega_d = omega
        method = "unstructured 1/sigma_max(S - I/2) (no slycot: a lower bound)"
    k = int(np.argmin(dm))
    tau, wc, frames = common_delay_margin(loop, L_w, omega)
    return Simultaneous(disk_margin=float(dm[k]), disk_gain_margin_db=float(dgm[k]),
                        disk_phase_margin_deg=float(dpm[k]), disk_frequency_rad_s=float(omega_d[k]),
                        delay_margin_s=float(tau), delay_crossover_rad_s=float(wc), delay_margin_frames=frames,
                        method=method)


def margins(loop: LoopAtTrim, omega: np.ndarray | None = None) -> Margins:
    """Every margin of the module docstring for ``loop``.

    Raises
    ------
    UserInputError
        The nominal closed loop is unstable (margins are undefined there); the growth rate is named.
    """
    omega = default_omega(loop.dt_s) if omega is None else np.asarray(omega, dtype=float)
    g = growth_rate_1_s(loop, loop.A_closed)
    if not g < GROWTH_TOL_1_S:
        raise UserInputError(f"the closed loop at trim is unstable (growth rate {g:.3g} 1/s): no margins")
    loops, resp = {}, {}
    for i, a in enumerate(ACTUATORS):
        loops[a], resp[a] = loop_margins(loop, i, omega)
    sim = simultaneous_margins(loop, omega)
    return Margins(loops=loops, simultaneous=sim, omega_rad_s=omega, responses=resp, nominal_growth_1_s=g)
