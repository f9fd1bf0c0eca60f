"""Loss-of-control stops and the ``held`` verdict of a JSBSim flight (issue 10 item 6, issue 14).

A flight that loses its commands must never read as completed. :class:`LossOfControlMonitor` is called once per
controller frame by :func:`autopilot.host.flight.fly`, before the host's own stall / ground / zero-g checks, and
returns a stop reason (a string) when the aircraft has departed, else ``None``:

========================  =================================================================  =====================
stop (reason starts with)  condition                                                          persistence
========================  =================================================================  =====================
``attitude upset``         ``|phi|`` above :attr:`phi_upset_rad` = clip(bank the commands     immediate (every
                           need + 30 deg, 60 deg, 90 deg): a roll towards inverted; or        frame)
                           ``|gamma|`` above 45 deg (commands are limited to 20 deg)
``bank beyond command``    ``|phi|`` above the bank the commands need + 15 deg                 2 s
``sideslip departure``     ``|beta|`` above 10 deg (every command asks for beta = 0)          1 s
``lost gamma command``     ``|gamma - gamma_ref|`` above 3 deg (about its value at t = 0;     3 s
                           and off the speed protection's limited command by as much)
``lost track command``     ``|psi - psi_ref|`` above 10 deg (about its value at t = 0)         5 s
``<axis> saturated``       the pitch, roll or yaw command at its limit (the host drives each  5 s
                           channel through one command; the FCS mixes it into every
                           effector of that channel, so the command at its clip is every
                           effector of the channel at its stop)
========================  =================================================================  =====================

``gamma_ref``/``psi_ref`` are the Eq. 31 responses of the flight file's commands with the law's own reference
coefficients (the same references :func:`autopilot.host.flight.summarize_flight` scores against), computed once
before the loop; for commands that arrive live (the plugin, :mod:`autopilot.host.plugin`), the same Eq. 31
response of the live commands as given, integrated frame by frame from the law's reference states at engagement
(:meth:`LossOfControlMonitor.live`, :class:`CommandReference`), with the same criteria. A law with a speed protection (output ``gamma_law_ref_rad``: its own Eq. 31 reference of the gamma
command it flies, :mod:`autopilot.laws.common.speed_protection`), flown in gusts the host knows (output
``gust_down_fps``, :mod:`autopilot.host.gusts`), has gamma lost only when gamma is off *both* references by more
than 3 deg, or off the file's by more than 3 deg plus the largest flight-path angle of the vertical air motion
``w_down / V`` over the last :data:`AIR_WINDOW_S` (downwards; upwards the same): at a throttle stop with the speed margin gone, the protection trades the commanded
flight path for airspeed (in severe turbulence a downdraft beyond the climb performance, measured on the c172s:
40-60 ft/s for 5-10 s, is 10-13 deg of gamma the engine cannot hold), and a law that holds the limited command is
in control. Without the protection's limit the two references are the same to integration precision, so nothing
changes; a law that loses its own reference still stops, and so does one whose protection limits for want of
thrust in still air (Concorde with its engines starved: ``tests/test_monitor.py``). Deviations are taken about their value at t = 0, so a flight restarted on a drifted track in wind
is not "lost" by its drift angle. A flight under ``[guidance]`` (commands made in flight) gets no tracking stops;
its ``held`` verdict covers it, and so does a law with ``follows_reference = False`` (the classical baseline and the
stock autopilot, which lag the reference by design). The bank the commands need is ``atan(V psi_dot / g)`` at the trim airspeed for the
largest psi rate of the commands (a guided flight: its ``bank_max_deg``). A tracking stop names the throttle when
it has sat at a stop meanwhile (not enough thrust for the flight: the speed protection trades gamma for speed).

The thresholds are loss-of-control limits, far outside what a flight that holds its commands shows (the figures in
the README: gamma within 0.01 deg, beta within 0.05 deg, bank within 1 deg of the need; in moderate turbulence
gamma within 1.7 deg). The sustained checks run every :attr:`check_every` frames (10 Hz), so the monitor costs
about 0.2 us per frame.

:func:`held_verdict` is the ``held`` key of ``summary.json``: completed, and the commands held within
:data:`HELD_TOLERANCES` (max deviations from the Eq. 31 references and max sideslip).
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from autopilot import metrics
from autopilot.conventions import DEG_PER_RAD, G_FTPS2, RAD_PER_DEG
from autopilot.laws.common.reference import reference_jerk

HELD_TOLERANCES: dict[str, float] = {"gamma_dev_deg": 0.5, "psi_dev_deg": 1.0, "max_abs_beta_deg": 2.0}
"""A completed flight *held* its commands when every one of these summary figures is at most its value: gamma and
the ground track within 0.5 deg and 1 deg of their Eq. 31 references at every sample, sideslip within 2 deg."""

UPSET_BANK_MARGIN_DEG: float = 30.0
UPSET_BANK_MIN_DEG: float = 60.0
UPSET_BANK_MAX_DEG: float = 90.0
UPSET_GAMMA_DEG: float = 45.0
BANK_MARGIN_DEG: float = 15.0
BANK_PERSIST_S: float = 2.0
BETA_MAX_DEG: float = 10.0
BETA_PERSIST_S: float = 1.0
GAMMA_DEV_MAX_DEG: float = 3.0
GAMMA_PERSIST_S: float = 3.0
PSI_DEV_MAX_DEG: float = 10.0
PSI_PERSIST_S: float = 5.0
SATURATION_PERSIST_S: float = 5.0
CHECK_PERIOD_S: float = 0.1
AIR_WINDOW_S: float = 10.0
"""How long the air mass's vertical motion is remembered by the gamma check (about the time scale L_w / V of a
Dryden vertical gust on a c172: 1750 ft at 180 ft/s): a protected flight that descended with the air regains the
airspeed it lost afterwards."""

EXPLAIN_BETA_DEG: float = 5.0
CHATTER_HZ: float = 10.0
"""Full swings per second of a surface command (total variation / twice its span) that :meth:`diagnose` calls
chatter, over a span of at least :data:`CHATTER_SPAN` of the surface's travel."""
CHATTER_SPAN: float = 0.25
_OWN_REASONS = ("attitude upset", "bank beyond command", "sideslip departure", "lost gamma command",
                "lost track command", "pitch channel", "roll channel", "yaw channel", "non-finite", "interrupted")
_AXES = ("elevator", "aileron", "rudder")
_CHANNEL = {"elevator": "pitch", "aileron": "roll", "rudder": "yaw"}


def reference_coefficients(law: Any) -> tuple[Sequence[float], Sequence[float]]:
    """The Eq. 31 reference coefficients ``(gamma, psi)`` a flight of ``law`` is scored against."""
    cfg = getattr(law, "config", None)
    if cfg is not None and hasattr(cfg, "reference_coefficients"):
        return cfg.reference_coefficients()
    from autopilot.laws.paper.six_dof import HostConfig

    return HostConfig().reference_coefficients()


REFERENCE_STATES: tuple[str, ...] = ("gamma_ref_rad", "gamma_ref_rate_rad_s", "gamma_ref_acc_rad_s2",
                                     "psi_ref_rad", "psi_ref_rate_rad_s", "psi_ref_acc_rad_s2")
"""The law's Eq. 31 reference states a live :class:`CommandReference` starts from (a missing derivative: 0)."""


_PI, _TWO_PI = math.pi, 2.0 * math.pi


class CommandReference:
    """The Eq. 31 reference of commands that arrive live (the plugin), integrated frame by frame as the laws
    integrate their own reference models: :func:`~autopilot.laws.common.reference.reference_jerk` with the law's
    reference coefficients (:func:`reference_coefficients`), explicit Euler at the controller frame (the host's
    :func:`~autopilot.host.frame.frame_stepper`), the track offset wrapped to +-pi. Driven by the commands *as
    given* (not after a speed protection's limit), it is the live counterpart of the profile references fly scores
    against; where no limit acts it equals the law's own reference to rounding.

    ``state``: ``[gamma, gamma', gamma'', psi, psi', psi'']`` (rad, rad/s, rad/s^2) of the current frame."""

    __slots__ = ("_k", "dt_s", "state")

    def __init__(self, law: Any, dt_s: float, start: Sequence[float]):
        (gc, gb, ga), (pc, pb, pa) = reference_coefficients(law)
        self._k = (float(ga), float(gb), float(gc), float(pa), float(pb), float(pc))
        self.dt_s = dt_s
        self.state = tuple(float(v) for v in start)

    @classmethod
    def from_state(cls, law: Any, dt_s: float, state: Sequence[float]) -> "CommandReference | None":
        """Started where the law's reference states are in ``state`` (None: the law has no gamma/psi reference)."""
        names = tuple(getattr(law, "state_names", ()))
        if "gamma_ref_rad" not in names or "psi_ref_rad" not in names:
            return None
        return cls(law, dt_s, [float(state[names.index(k)]) if k in names else 0.0 for k in REFERENCE_STATES])

    def step(self, gamma_cmd_rad: float, psi_cmd_rad: float) -> tuple[float, ...]:
        """Advance one frame on the commands; returns the state *before* the step (this frame's reference)."""
        g, g1, g2, p, p1, p2 = now = self.state
        ga, gb, gc, pa, pb, pc = self._k
        dt = self.dt_s
        self.state = (g + dt * g1, g1 + dt * g2, g2 + dt * reference_jerk(ga, gb, gc, g1, g2, g - gamma_cmd_rad),
                      p + dt * p1, p1 + dt * p2,
                      p2 + dt * reference_jerk(pa, pb, pc, p1, p2, (p - psi_cmd_rad + _PI) % _TWO_PI - _PI))
        return now


def bank_needed_rad(psi_cmd_rad: Sequence[float], dt_s: float, vt_fps: float, guidance: dict | None = None) -> float:
    """Bank of a level coordinated turn at the largest ground-track rate of the commands, ``atan(V psi_dot / g)``."""
    p = np.asarray(psi_cmd_rad, dtype=float)
    rate = float(np.max(np.abs(np.diff(p)))) / dt_s if p.size > 1 else 0.0
    phi = math.atan(vt_fps * rate / G_FTPS2)
    if guidance and guidance.get("heading_select"):
        phi = max(phi, float(guidance.get("bank_max_deg", 30.0)) * RAD_PER_DEG)
    return phi


class LossOfControlMonitor:
    """Per-frame loss-of-control checks of one flight (see the module docstring for the table).

    Parameters
    ----------
    law : the flight's law (its ``output_names``, ``config.reference_coefficients()``)
    limits : the three :class:`~autopilot.laws.interface.SurfaceLimits` of the host, in the law's units
    dt_s : controller frame, s
    gamma_cmd_rad, psi_cmd_rad : the commands at every frame (the loop's own lists)
    vt_fps : trim true airspeed
    guidance : the flight file's ``[guidance]`` table (no tracking stops when it is not empty)

    **Live references** (:meth:`live`, the plugin's mode, :mod:`autopilot.host.plugin`): commands that arrive
    during the flight have no profile to precompute, so the monitor integrates their Eq. 31 reference frame by
    frame (:class:`CommandReference`, the commands *as given* to :meth:`check`, not after a speed protection's
    limit), started from the law's reference states at engagement (``state0``; a law without them gets no
    tracking stops). The law's own limited reference (output ``gamma_law_ref_rad``) is, as in a profile flight,
    only the alternative within what the air explains. The bank the commands need is then the running maximum
    over the flight of ``atan(V psi_ref_rate / g)`` (the live counterpart of the profile's largest track rate;
    from the first frame, so a turn in progress at engagement needs its bank). Every criterion, tolerance and
    persistence is the table's.
    """

    def __init__(self, law: Any, limits: Sequence[Any], dt_s: float, gamma_cmd_rad: Sequence[float] | None,
                 psi_cmd_rad: Sequence[float] | None, vt_fps: float, guidance: dict | None = None,
                 state0: Sequence[float] | None = None):
        self.dt_s = dt_s
        self.vt_fps = vt_fps
        self.check_every = max(1, int(round(CHECK_PERIOD_S / dt_s)))
        self.live = gamma_cmd_rad is None
        self._cref: CommandReference | None = None
        self._ref_now: tuple[float, ...] | None = None
        self.reference_rows: list[tuple[float, ...]] = []
        if self.live:  # the Eq. 31 reference of the live commands, from the law's at engagement (class docstring)
            if state0 is not None:
                self._cref = CommandReference.from_state(law, dt_s, state0)
            self.tracking = self._cref is not None and getattr(law, "follows_reference", True)
            self.phi_need_rad = 0.0
        else:
            n = len(gamma_cmd_rad)
            guided = bool(guidance) or "gamma_guidance_cmd_rad" in tuple(getattr(law, "output_names", ()))
            self.tracking = not guided and n > 1 and getattr(law, "follows_reference", True)
            if self.tracking:
                kg, kp = reference_coefficients(law)
                t = np.arange(n) * dt_s
                # arrays (read at 10 Hz only): a one-hour flight's references as lists would take 20 MB
                self.gamma_ref = np.asarray(metrics.reference_response(t, gamma_cmd_rad, kg,
                                                                       y0=float(gamma_cmd_rad[0])))
                self.psi_ref = np.asarray(metrics.reference_response(t, psi_cmd_rad, kp, y0=float(psi_cmd_rad[0])))
            self.phi_need_rad = bank_needed_rad(psi_cmd_rad, dt_s, vt_fps, guidance)
        self._set_need(self.phi_need_rad)
        if self._cref is not None:
            self._need_at(abs(self._cref.state[4]))
        self._ref_step = self._cref.step if self._cref is not None else None  # bound once: called every frame
        self._ref_append = self.reference_rows.append
        self.gamma_upset_rad = UPSET_GAMMA_DEG * RAD_PER_DEG
        outn = tuple(getattr(law, "output_names", ()))
        # the law's own reference of the gamma command it flies (limited by its speed protection), if it has one
        self._i_law_ref = outn.index("gamma_law_ref_rad") if "gamma_law_ref_rad" in outn else -1
        # the vertical gust the host flies the law in (autopilot.host.gusts: the air mass's motion, known to the
        # host, not to the law): how far the limited command may take gamma below (above) the file's reference
        self._i_gust_down = outn.index("gust_down_fps") if "gust_down_fps" in outn else -1
        if self._i_law_ref < 0 or self._i_gust_down < 0:
            self._i_law_ref = -1  # no air-mass motion known: the file's reference alone
        self._dev0_law = 0.0
        self._air = collections.deque(maxlen=max(1, int(round(AIR_WINDOW_S / (self.check_every * dt_s)))))
        self.limits = tuple((lim.min_rad, lim.max_rad, 1e-6 * max(1e-9, lim.max_rad - lim.min_rad)) for lim in limits)
        self._n = {"bank": self._frames(BANK_PERSIST_S), "beta": self._frames(BETA_PERSIST_S),
                   "gamma": self._frames(GAMMA_PERSIST_S), "psi": self._frames(PSI_PERSIST_S),
                   "sat": self._frames(SATURATION_PERSIST_S)}
        self._count = {"bank": 0, "beta": 0, "gamma": 0, "psi": 0, "elevator": 0, "aileron": 0, "rudder": 0,
                       "throttle": 0}
        self._dev0: tuple[float, float] | None = None
        self._next_k = 0

    @classmethod
    def live(cls, law: Any, limits: Sequence[Any], dt_s: float, vt_fps: float,
             state0: Sequence[float] | None = None) -> "LossOfControlMonitor":
        """The monitor of a flight whose commands arrive live (class docstring): :meth:`check` then takes the law's
        state (``state0``: the law's state at engagement, for the bank of a turn in progress)."""
        return cls(law, limits, dt_s, None, None, vt_fps, state0=state0)

    def continue_from(self, other: "LossOfControlMonitor") -> None:
        """Carry the persistence counters, the deviations at t = 0, the air-mass window and the bank needed so far
        over from ``other`` (the same flight's monitor before the law was rebuilt: a re-identification)."""
        self._count = dict(other._count)
        self._dev0, self._dev0_law = other._dev0, other._dev0_law
        if self._cref is not None and other._cref is not None:
            self._cref.state = other._cref.state  # the commands' reference goes on (the law's coefficients)
        self._air.extend(other._air)
        self._need_at_rad(other.phi_need_rad)

    def _set_need(self, phi_need_rad: float) -> None:
        self.phi_need_rad = phi_need_rad
        need_deg = phi_need_rad * DEG_PER_RAD
        self.phi_upset_rad = min(max(need_deg + UPSET_BANK_MARGIN_DEG, UPSET_BANK_MIN_DEG),
                                 UPSET_BANK_MAX_DEG) * RAD_PER_DEG
        self.phi_excess_rad = phi_need_rad + BANK_MARGIN_DEG * RAD_PER_DEG

    def _need_at_rad(self, phi_rad: float) -> None:
        if phi_rad > self.phi_need_rad:
            self._set_need(phi_rad)

    def _need_at(self, psi_rate_rad_s: float) -> None:
        """The live bank needed: at least that of a level coordinated turn at ``psi_rate_rad_s``."""
        if psi_rate_rad_s == psi_rate_rad_s:
            self._need_at_rad(math.atan(self.vt_fps * psi_rate_rad_s / G_FTPS2))

    def _frames(self, seconds: float) -> int:
        """Consecutive sustained checks that make ``seconds``."""
        return max(1, int(math.ceil(seconds / (self.check_every * self.dt_s) - 1e-9)))

    # ------------------------------------------------------------ the per-frame call
    def check(self, k: int, snap: Sequence[float], out: Sequence[float],
              state: Sequence[float] | None = None, gamma_cmd_rad: float = 0.0,
              psi_cmd_rad: float = 0.0) -> str | None:
        """Stop reason at frame ``k`` (snapshot in SNAPSHOT_NAMES order, the law's outputs; live: the law's state
        and the commands as given of that frame, called once per frame: the commands' reference advances here and
        its value at each frame is kept in :attr:`reference_rows`), else None."""
        step = self._ref_step
        if step is not None:
            self._ref_now = now = step(gamma_cmd_rad, psi_cmd_rad)
            self._ref_append(now)
        phi = snap[0]
        lim = self.phi_upset_rad
        if not -lim < phi < lim or not -self.gamma_upset_rad < snap[8] < self.gamma_upset_rad:
            return self.attitude_reason(snap)
        if k < self._next_k:
            return None
        self._next_k = k + self.check_every
        return self._sustained(k, snap, out, state)

    def attitude_reason(self, snap: Sequence[float]) -> str | None:
        """``attitude upset: ...`` when the snapshot's bank or flight-path angle is beyond the upset limits (also
        what the host reports instead of a law's own zero-g stop while the aircraft rolls inverted)."""
        phi, gamma = snap[0], snap[8]
        if phi != phi or gamma != gamma:
            return None  # the host reports a non-finite state
        if abs(phi) >= self.phi_upset_rad:
            what = "inverted" if abs(phi) > 0.5 * math.pi else "rolling off"
            return (f"attitude upset: bank {phi * DEG_PER_RAD:+.0f} deg ({what}) beyond "
                    f"{self.phi_upset_rad * DEG_PER_RAD:.0f} deg (the commands need "
                    f"{self.phi_need_rad * DEG_PER_RAD:.0f} deg)")
        if abs(gamma) >= self.gamma_upset_rad:
            return (f"attitude upset: flight-path angle {gamma * DEG_PER_RAD:+.0f} deg beyond "
                    f"{UPSET_GAMMA_DEG:g} deg")
        return None

    def explain(self, snap: Sequence[float], reason: str) -> str:
        """A stop ``reason`` (stall, zero-g, a law's own stop) with the departure that led to it, when the last
        snapshot shows one: an attitude upset, a bank beyond what the commands need + 15 deg, or ``|beta|`` above
        5 deg. The host's own reason is kept at the end (``... ending in zero-g singularity ...``)."""
        if not snap or reason.startswith(_OWN_REASONS):
            return reason
        upset = self.attitude_reason(snap)
        if upset is not None:
            return f"{upset}, ending in {reason}"
        phi, beta = snap[0], snap[6]
        if abs(phi) > self.phi_excess_rad:
            return (f"lateral departure: bank {phi * DEG_PER_RAD:+.0f} deg where the commands need "
                    f"{self.phi_need_rad * DEG_PER_RAD:.0f} deg (sideslip {beta * DEG_PER_RAD:+.1f} deg), "
                    f"ending in {reason}")
        if abs(beta) > EXPLAIN_BETA_DEG * RAD_PER_DEG:
            return f"sideslip departure: beta {beta * DEG_PER_RAD:+.1f} deg, ending in {reason}"
        return reason

    def diagnose(self, log: Any, reason: str) -> str:
        """A stop ``reason`` with what the log shows about it: a surface command that *chatters* over the last
        second (:data:`CHATTER_HZ` full swings per second or more across a quarter of its travel; a loop closed at
        the frame rate, e.g. through a measured signal that feels the surface within the frame) is named, because
        a saturation check sampling it reads it as pinned at one limit."""
        if log is None or len(log) < 8:
            return reason
        row_dt = float(log.time_s.iloc[-2] - log.time_s.iloc[-3]) if "time_s" in log.columns else self.dt_s
        row_dt = row_dt if row_dt > 0 else self.dt_s
        n = int(round(1.0 / row_dt))
        notes = []
        for i, axis in enumerate(_AXES):
            col = f"{axis}_cmd_rad"
            if col not in log.columns:
                continue
            x = log[col].to_numpy(dtype=float)[-n:]
            lo, hi, _ = self.limits[i]
            span = float(np.max(x) - np.min(x)) if len(x) else 0.0
            if len(x) < 4 or not span > CHATTER_SPAN * (hi - lo):
                continue
            swings_hz = float(np.sum(np.abs(np.diff(x)))) / (2.0 * span) / (len(x) * row_dt)
            if swings_hz >= CHATTER_HZ:
                notes.append(f"the {axis} command chatters between {np.min(x):.3g} and {np.max(x):.3g} rad at "
                             f"about {swings_hz:.0f} Hz in the last {len(x) * row_dt:.1f} s (a loop closed at "
                             f"the frame rate)")
        return reason + ("; " + "; ".join(notes) if notes else "")

    def _sustained(self, k: int, snap: Sequence[float], out: Sequence[float],
                   state: Sequence[float] | None = None) -> str | None:
        c, n = self._count, self._n
        period = self.check_every * self.dt_s
        ref = self._ref_now
        if ref is not None:
            self._need_at(abs(ref[4]))
        phi, beta = snap[0], snap[6]
        if abs(phi) > self.phi_excess_rad:
            c["bank"] += 1
            if c["bank"] >= n["bank"]:
                return (f"bank beyond command: |bank| {abs(phi) * DEG_PER_RAD:.0f} deg > "
                        f"{self.phi_excess_rad * DEG_PER_RAD:.0f} deg (the commands need "
                        f"{self.phi_need_rad * DEG_PER_RAD:.0f} deg) for {c['bank'] * period:.1f} s")
        else:
            c["bank"] = 0
        if abs(beta) > BETA_MAX_DEG * RAD_PER_DEG:
            c["beta"] += 1
            if c["beta"] >= n["beta"]:
                return (f"sideslip departure: |beta| {abs(beta) * DEG_PER_RAD:.1f} deg > {BETA_MAX_DEG:g} deg "
                        f"for {c['beta'] * period:.1f} s")
        else:
            c["beta"] = 0
        thr = out[3]
        c["throttle"] = c["throttle"] + 1 if (thr >= 1.0 - 1e-6 or thr <= 1e-6) else 0
        for i, axis in enumerate(_AXES):
            lo, hi, eps = self.limits[i]
            v = out[i]
            if v <= lo + eps or v >= hi - eps:
                c[axis] += 1
                if c[axis] >= n["sat"]:
                    side = "lower" if v <= lo + eps else "upper"
                    return (f"{_CHANNEL[axis]} channel saturated: {axis} command at its {side} limit "
                            f"({(lo if side == 'lower' else hi):.3g}) for {c[axis] * period:.1f} s")
            else:
                c[axis] = 0
        if not self.tracking:
            return None
        if self.live:
            dg = snap[8] - ref[0]
            dp = snap[9] - ref[3]
        elif k < len(self.gamma_ref):
            dg = snap[8] - float(self.gamma_ref[k])
            dp = snap[9] - float(self.psi_ref[k])
        else:
            return None
        i_lr = self._i_law_ref
        dl = snap[8] - out[i_lr] if i_lr >= 0 else 0.0
        if self._dev0 is None:
            self._dev0 = (dg, dp)
            self._dev0_law = dl
        dg -= self._dev0[0]
        dp -= self._dev0[1]
        if i_lr >= 0:
            dl -= self._dev0_law
            # the air mass's flight-path angle (w_down / V: a constant path through descending air is that much
            # below over the ground), its extremes over the last AIR_WINDOW_S
            self._air.append(out[self._i_gust_down] / max(snap[10], 1.0))
            down, up = max(0.0, max(self._air)), max(0.0, -min(self._air))
            lim = GAMMA_DEV_MAX_DEG * RAD_PER_DEG
            if abs(dl) < abs(dg) and -lim - down <= dg <= lim + up:
                dg = dl  # held the command as the speed protection limited it, within what the air explains
        return (self._lost("gamma", dg, GAMMA_DEV_MAX_DEG, "gamma", ("below", "above"), thr, period)
                or self._lost("psi", dp, PSI_DEV_MAX_DEG, "track", ("left of", "right of"), thr, period))

    def _lost(self, key: str, dev_rad: float, limit_deg: float, what: str, sides: tuple[str, str], thr: float,
              period: float) -> str | None:
        """The sustained tracking check of one channel: its counter, and the stop reason once it has run out."""
        c = self._count
        if abs(dev_rad) <= limit_deg * RAD_PER_DEG:
            c[key] = 0
            return None
        c[key] += 1
        if c[key] < self._n[key]:
            return None
        return (f"lost {what} command: {what} {abs(dev_rad) * DEG_PER_RAD:.1f} deg "
                f"{sides[0] if dev_rad < 0 else sides[1]} its reference (> {limit_deg:g} deg) for "
                f"{c[key] * period:.1f} s" + self._throttle_note(thr))

    def _throttle_note(self, thr: float) -> str:
        n = self._count["throttle"]
        if n * self.check_every * self.dt_s < 1.0:
            return ""
        return (f"; throttle at its {'upper' if thr > 0.5 else 'lower'} stop ({thr:.2f}) for "
                f"{n * self.check_every * self.dt_s:.1f} s (the thrust cannot hold the speed in this flight)")


def zero_g_stop_band(law: Any) -> tuple[float, float]:
    """``(lo, hi)`` rad/s: the host's zero-g stop counts a frame while ``lo < |n| < hi`` (``n`` the law's
    ``n_rad_s`` output; ``hi = singular_tol_g g/V0`` of the law's configuration, 0 without one: never).

    The stop is for the zero-g singularity of D's inversion (Eq. 27), so it applies only where the law inverts D.
    A law with a track fade (:mod:`autopilot.laws.common.track_fade`) does not where the track channel has no
    authority, ``|n| <= lo_g g/V0``: there the roll input is the roll hold and the gamma input moves along the gamma
    row of D (whatever the floored inversion gave is replaced), so ``lo = lo_g g/V0``; the guard stays in force
    where the law still inverts D (between ``lo_g`` and ``singular_tol_g``, if a configuration sets the tolerance
    above ``lo_g``). Measured, 737 straight twin in severe gusts: n at 0.03-0.1 g for 0.5 s in an updraft stopped
    the flight as a zero-g singularity, flown on without the stop it held gamma within 0.8 deg. A flight that
    really departs near zero g still stops by the monitor's attitude, sideslip and tracking checks."""
    cfg = getattr(law, "config", None)
    nominal = getattr(law, "nominal", None)
    if cfg is None or nominal is None:
        return -1.0, 0.0
    gV = nominal.g_over_V
    hi = float(getattr(cfg, "singular_tol_g", 0.0) or 0.0) * gV
    fade = getattr(cfg, "track_fade", None)
    lo = fade.lo_g * gV if fade is not None else -1.0
    return lo, hi


def held_verdict(summary: dict[str, Any], tolerances: dict[str, float] | None = None, log: Any = None) -> dict[str, Any]:
    """``held`` (bool), ``held_tolerances`` and ``held_reason`` for a flight's summary: held means completed and
    every figure of ``tolerances`` (default :data:`HELD_TOLERANCES`) at most its tolerance; a missing or NaN figure
    is not held. With the flight's ``log``, a reason also says how long the throttle sat at its upper stop and the
    speed protection limited the gamma command (the thrust does not sustain the flight)."""
    tol = dict(HELD_TOLERANCES if tolerances is None else tolerances)
    why = []
    if not summary.get("completed", False):
        why.append(f"not completed ({summary.get('stop_reason', '')})")
    for key, limit in tol.items():
        v = summary.get(key)
        if v is None or not (float(v) <= limit):
            why.append(f"{key} {float('nan') if v is None else float(v):.3g} > {limit:g}")
    if why and log is not None and len(log) > 1 and "throttle_pos_norm" in log.columns:
        dt = float(log.time_s.iloc[1] - log.time_s.iloc[0])
        t_thr = float((log.throttle_pos_norm >= 1.0 - 1e-3).sum()) * dt
        t_spd = float(log.speed_limit_active.astype(bool).sum()) * dt if "speed_limit_active" in log.columns else 0.0
        if t_thr >= 1.0:
            why.append(f"throttle at its upper stop for {t_thr:.1f} s"
                       + (f", gamma command limited by the speed protection for {t_spd:.1f} s (the thrust does not "
                          "sustain the commanded gamma)" if t_spd > 0 else ""))
    return {"held": not why, "held_tolerances": tol, "held_reason": "; ".join(why)}


__all__ = ["LossOfControlMonitor", "held_verdict", "zero_g_stop_band", "HELD_TOLERANCES", "reference_coefficients", "bank_needed_rad"]
