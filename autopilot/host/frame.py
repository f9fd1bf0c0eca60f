"""One controller frame on JSBSim, the one stepper of the flight-file loop and of the plugin.

Both hosts fly a law the same way every frame: read the snapshot through cached property nodes (the ground track
unwrapped to a continuous angle), evaluate the law, write the surface commands (law output / surface gain, plus the
host's offsets) and the throttles, and integrate the controller state (forward Euler). :func:`frame_stepper`
builds that frame once per flight (per engagement in the plugin) as one generated function with every node,
gain and offset bound as a local name, so the per-frame cost is one Python call; what differs between the hosts
is chosen when it is built, not tested per frame:

* ``offsets`` (plugin): commands ``out * (1/gain) - trim + offset`` (the command that continues the user's at
  engagement); without them ``out * (1/gain)``;
* ``throttle_offset`` (plugin), extra throttles (multi-engine) and ``property_writes`` (a law's own outputs to
  properties, e.g. the stock-autopilot driver's ``ap/`` setpoints) are written in order, unrolled;
* ``beta_fade`` (plugin): the law sees ``beta - off`` and ``beta_dot + off * k`` (the caller decays ``off``); the
  returned snapshot is the measured one.

``advance(x, gamma_cmd_rad, psi_cmd_rad[, off]) -> (snapshot, outputs, x_next, ce, ca, cr)``: ``x_next`` is the
controller state integrated over the frame (explicit Euler, ``x + dt * x_dot`` per state, unrolled); the
caller keeps ``x`` for the log and adopts ``x_next`` once its stop checks pass. The FDM is not run here: each host
runs it after its own checks. ``state() -> (psi_rad, psi_raw_prev_rad)``: the unwrapped track and the last raw
reading, for a host that rebuilds the stepper (the plugin after a re-identification).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from typing import Any

SIGNAL_PATHS: dict[str, str] = {
    "phi_rad": "attitude/phi-rad", "p_rad_s": "velocities/p-rad_sec", "q_rad_s": "velocities/q-rad_sec",
    "r_rad_s": "velocities/r-rad_sec", "alpha_rad": "aero/alpha-rad", "alpha_dot_rad_s": "aero/alphadot-rad_sec",
    "beta_rad": "aero/beta-rad", "beta_dot_rad_s": "aero/betadot-rad_sec", "gamma_rad": "flight-path/gamma-rad",
    "psi_rad": "flight-path/psi-gt-rad", "vt_fps": "velocities/vt-fps", "h_ft": "position/h-sl-ft",
    "vc_kts": "velocities/vc-kts", "theta_rad": "attitude/theta-rad", "throttle_pos_norm": "fcs/throttle-pos-norm",
}
"""Every property the hosts read (checked against the catalog at load through :meth:`FDM.node`); the first 12 are
the snapshot, in :data:`autopilot.laws.interface.SNAPSHOT_NAMES` order."""

SNAPSHOT_SIGNALS: tuple[str, ...] = tuple(SIGNAL_PATHS)[:12]


def unwrap_start(psi_rad: float, psi_raw_rad: float) -> float:
    """The continuous track that starts nearest ``psi_rad`` at the raw (0..2 pi) reading ``psi_raw_rad``."""
    return psi_rad + ((psi_raw_rad - psi_rad + math.pi) % (2.0 * math.pi) - math.pi)


@functools.lru_cache(maxsize=64)
def _maker(n_states: int, n_throttles: int, n_props: int, offsets: bool, throttle_offset: bool,
           beta_fade: bool) -> tuple[Callable, str]:
    """The compiled ``make`` of one frame layout and its source (compiled once per layout, ~1 ms)."""
    src = _source(n_states, n_throttles, n_props, offsets, throttle_offset, beta_fade)
    ns: dict[str, Any] = {"math": math}
    exec(compile(src, "<autopilot.host.frame>", "exec"), ns)  # noqa: S102 - our own template
    return ns["make"], src


def _source(n_states: int, n_throttles: int, n_props: int, offsets: bool, throttle_offset: bool,
            beta_fade: bool) -> str:
    a = "".join(f"a{i}, " for i in range(n_states))
    b = "".join(f"b{i}, " for i in range(n_states))
    nxt = "".join(f"a{i} + dt * b{i}, " for i in range(n_states))
    off = " - te + oe", " - ta + oa", " - tr + orr"
    lines = [
        "def make(reads, step, writes, thr_writes, prop_writes, ge, ga, gr, te, ta, tr, oe, oa, orr, thr_off,",
        "         fade_k, dt, psi, psi_raw_prev):",
        "    r_phi, r_p, r_q, r_r, r_al, r_ald, r_be, r_bed, r_ga, r_psi, r_vt, r_h = reads",
        "    w_e, w_a, w_r = writes",
        *(f"    w_t{i} = thr_writes[{i}]" for i in range(n_throttles)),
        *(f"    i_p{i}, w_p{i} = prop_writes[{i}]" for i in range(n_props)),
        "    pi, two_pi = math.pi, 2.0 * math.pi",
        f"    def advance(x, gcmd, pcmd{', off' if beta_fade else ''}):",
        "        nonlocal psi, psi_raw_prev",
        "        psi_raw = r_psi()",
        "        d = psi_raw - psi_raw_prev",
        "        if d > pi:",
        "            d -= two_pi",
        "        elif d < -pi:",
        "            d += two_pi",
        "        psi += d",
        "        psi_raw_prev = psi_raw",
        "        snap = (r_phi(), r_p(), r_q(), r_r(), r_al(), r_ald(), r_be(), r_bed(), r_ga(), psi, r_vt(), r_h())",
    ]
    if beta_fade:
        lines += [
            "        if off:",
            "            out, xd = step(snap[:6] + (snap[6] - off, snap[7] + off * fade_k) + snap[8:], x, gcmd, pcmd)",
            "        else:",
            "            out, xd = step(snap, x, gcmd, pcmd)",
        ]
    else:
        lines.append("        out, xd = step(snap, x, gcmd, pcmd)")
    lines += [
        f"        ce = out[0] * ge{off[0] if offsets else ''}",
        f"        ca = out[1] * ga{off[1] if offsets else ''}",
        f"        cr = out[2] * gr{off[2] if offsets else ''}",
        "        w_e(ce)",
        "        w_a(ca)",
        "        w_r(cr)",
    ]
    if n_throttles:
        lines.append(f"        thr = out[3]{' + thr_off' if throttle_offset else ''}")
        lines += [f"        w_t{i}(thr)" for i in range(n_throttles)]
    lines += [f"        w_p{i}(out[i_p{i}])" for i in range(n_props)]
    if n_states:
        lines += [f"        {a}= x", f"        {b}= xd", f"        return snap, out, ({nxt}), ce, ca, cr"]
    else:
        lines.append("        return snap, out, (), ce, ca, cr")
    lines += [
        "    def state():",
        "        return psi, psi_raw_prev",
        "    return advance, state",
    ]
    return "\n".join(lines) + "\n"


def frame_stepper(reads: Sequence[Callable[[], float]], step: Callable, writes: Sequence[Callable[[float], Any]],
                  throttle_writes: Sequence[Callable[[float], Any]], inverse_gains: Sequence[float], *,
                  n_states: int, dt_s: float, psi_rad: float, psi_raw_prev_rad: float,
                  trim_norm: Sequence[float] | None = None, offsets: Sequence[float] | None = None,
                  throttle_offset: float | None = None, beta_fade_k: float | None = None,
                  property_writes: Sequence[tuple[int, Callable[[float], Any]]] = ()) -> tuple[Callable, Callable]:
    """The frame function ``advance`` and its ``state`` accessor (module docstring).

    Parameters
    ----------
    reads : the 12 snapshot readers (``get_double_value`` of the nodes of :data:`SNAPSHOT_SIGNALS`, in order)
    step : the law's ``step(snapshot, x, gamma_cmd_rad, psi_cmd_rad) -> (outputs, x_dot)``
    writes : the elevator, aileron and rudder command writers (``fcs/*-cmd-norm``)
    throttle_writes : one writer per engine (all get ``outputs[3]``, plus ``throttle_offset``)
    inverse_gains : 1 / surface gain per axis (command per law unit)
    n_states : length of the controller state
    dt_s : the controller frame (Euler step), s
    psi_rad, psi_raw_prev_rad : the continuous track and the raw reading it was unwrapped from
    trim_norm, offsets : with ``offsets``: command = output / gain - trim_norm + offset, per axis
    throttle_offset : added to ``outputs[3]`` for the throttles
    beta_fade_k : with it, ``advance`` takes ``off`` (the sideslip fade-in, see the module docstring)
    property_writes : ``(output index, writer)`` pairs written after the throttles
    """
    make, src = _maker(int(n_states), len(throttle_writes), len(property_writes), offsets is not None,
                       throttle_offset is not None, beta_fade_k is not None)
    te, ta, tr = tuple(trim_norm) if trim_norm is not None else (0.0, 0.0, 0.0)
    oe, oa, orr = tuple(offsets) if offsets is not None else (0.0, 0.0, 0.0)
    ge, ga, gr = inverse_gains
    advance, state = make(tuple(reads), step, tuple(writes), tuple(throttle_writes), tuple(property_writes),
                                ge, ga, gr, te, ta, tr, oe, oa, orr,
                                throttle_offset if throttle_offset is not None else 0.0,
                                beta_fade_k if beta_fade_k is not None else 0.0, dt_s, psi_rad, psi_raw_prev_rad)
    advance.__frame_source__ = src
    return advance, state


__all__ = ["SIGNAL_PATHS", "SNAPSHOT_SIGNALS", "frame_stepper", "unwrap_start"]
