"""Guidance modes on top of the gamma/psi autopilot: altitude hold/select and heading select.

Pure functions of the measured signals plus explicit state, like the laws below them:

* **Altitude hold / select** (:func:`altitude_gamma_cmd_rad`): a first-order climb-rate command
  ``h_dot_c = (h_sel - h) / tau_h``, limited to ``|h_dot_c| <= V sin(gamma_max)``, turned into the flight-path
  command ``gamma_c = asin(h_dot_c / V)``. In a hold (``h_sel`` = the altitude at engagement) a disturbance of
  ``dh`` ft asks for ``dh / (tau_h V)`` rad of gamma; a select of a distant altitude climbs or descends at
  ``gamma_max`` and captures with the time constant ``tau_h``.
* **Heading select** (:func:`heading_select_rate_rad_s`): the psi command moves toward the selected track the short
  way round at the turn rate a coordinated level turn reaches at the bank limit, ``g tan(phi_max) / V``
  (:func:`bank_limited_rate_rad_s`), slowing down within ``capture_s`` of the target (``rate = err / capture_s``
  below the limit), so the commanded bank never exceeds ``phi_max`` in a steady turn.

:class:`GuidedLaw` puts either mode in front of any host law (the interface of :mod:`autopilot.host.flight`):
the flight file's gamma command is replaced by the altitude-hold command and its psi command becomes the
*selected* track that the heading select ramps toward. Its extra state is the ramped psi command.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from autopilot.conventions import G_FTPS2, RAD_PER_DEG, wrap_pi
from autopilot.errors import UserInputError

ALTITUDE_SELECT_FT: tuple[float, float] = (100.0, 60000.0)
"""Selectable altitudes, ft: the flight file's range of initial altitudes (a NaN, an infinite or a negative
selection would command the zero-g dive or climb of a saturated altitude error)."""


@dataclass(frozen=True)
class AltitudeHold:
    """Altitude hold/select settings.

    Parameters
    ----------
    altitude_ft : float or None
        Selected altitude above sea level, ft; None holds the altitude at engagement (t = 0).
    time_constant_s : float
        ``tau_h`` of ``h_dot_c = (h_sel - h) / tau_h``, s (> 0).
    gamma_max_rad : float
        Limit on the commanded |gamma|, rad (0, 20 deg].
    """

    altitude_ft: float | None = None
    time_constant_s: float = 8.0
    gamma_max_rad: float = 5.0 * RAD_PER_DEG

    def __post_init__(self):
        if self.altitude_ft is not None and not ALTITUDE_SELECT_FT[0] <= self.altitude_ft <= ALTITUDE_SELECT_FT[1]:
            raise UserInputError(f"altitude select altitude_ft = {self.altitude_ft!r}; allowed: "
                                 f"[{ALTITUDE_SELECT_FT[0]:g}, {ALTITUDE_SELECT_FT[1]:g}] ft")
        if not 0 < self.time_constant_s < math.inf:
            raise UserInputError(f"altitude hold time_constant_s = {self.time_constant_s!r}; allowed: > 0")
        if not 0 < self.gamma_max_rad <= 20.0 * RAD_PER_DEG:
            raise UserInputError(f"altitude hold gamma_max_deg = {self.gamma_max_rad / RAD_PER_DEG:g}; "
                                 "allowed: (0, 20]")


@dataclass(frozen=True)
class HeadingSelect:
    """Heading (ground-track) select settings.

    Parameters
    ----------
    bank_max_rad : float
        Bank limit that sets the commanded turn rate, rad (0, 60 deg].
    capture_s : float
        Time constant of the capture near the selected track, s (> 0).
    """

    bank_max_rad: float = 30.0 * RAD_PER_DEG
    capture_s: float = 2.0

    def __post_init__(self):
        if not 0 < self.bank_max_rad <= 60.0 * RAD_PER_DEG:
            raise UserInputError(f"heading select bank_max_deg = {self.bank_max_rad / RAD_PER_DEG:g}; "
                                 "allowed: (0, 60]")
        if not 0 < self.capture_s < math.inf:
            raise UserInputError(f"heading select capture_s = {self.capture_s!r}; allowed: > 0")


def altitude_gamma_cmd_rad(h_ft: float, h_sel_ft: float, vt_fps: float, time_constant_s: float,
                           gamma_max_rad: float) -> float:
    """Flight-path command (rad) of the altitude hold/select: ``asin(clip((h_sel - h)/tau_h, +-V sin(gamma_max))/V)``.

    Parameters
    ----------
    h_ft, h_sel_ft : float
        Measured and selected altitude, ft.
    vt_fps : float
        True airspeed, ft/s (> 0).
    time_constant_s : float
        tau_h, s.
    gamma_max_rad : float
        Limit on |gamma_c|, rad.
    """
    if vt_fps <= 1.0:
        return 0.0
    hdot_max = vt_fps * math.sin(gamma_max_rad)
    hdot = (h_sel_ft - h_ft) / time_constant_s
    hdot = max(-hdot_max, min(hdot_max, hdot))
    return math.asin(hdot / vt_fps)


def bank_limited_rate_rad_s(vt_fps: float, bank_max_rad: float, g_ftps2: float = G_FTPS2) -> float:
    """Turn rate of a coordinated level turn at the bank limit, ``g tan(phi_max) / V`` (rad/s)."""
    return g_ftps2 * math.tan(bank_max_rad) / max(vt_fps, 1.0)


def heading_select_rate_rad_s(psi_cmd_rad: float, psi_sel_rad: float, vt_fps: float, bank_max_rad: float,
                              capture_s: float) -> float:
    """Rate (rad/s) of the ramped psi command toward the selected track, the short way round.

    ``err = wrap(psi_sel - psi_cmd)``; ``rate = clip(err / capture_s, +-g tan(phi_max)/V)``.
    """
    err = wrap_pi(psi_sel_rad - psi_cmd_rad)
    top = bank_limited_rate_rad_s(vt_fps, bank_max_rad)
    return max(-top, min(top, err / capture_s))


def from_table(table: dict[str, Any], where: str = "[guidance]") -> tuple[AltitudeHold | None, HeadingSelect | None]:
    """Guidance settings from a TOML table (flight or campaign file)::

        [guidance]
        altitude_hold = true          # or altitude_ft = 4500 (select)
        altitude_time_constant_s = 8
        gamma_max_deg = 5
        heading_select = true
        bank_max_deg = 30
        heading_capture_s = 2

    Raises
    ------
    UserInputError
        Unknown key or bad value (named, with the allowed keys).
    """
    allowed = ("altitude_hold", "altitude_ft", "altitude_time_constant_s", "gamma_max_deg", "heading_select",
               "bank_max_deg", "heading_capture_s")
    for k, v in table.items():
        if k not in allowed:
            raise UserInputError(f"{where}: unknown key {k!r}; allowed: {', '.join(allowed)}")
        if k in ("altitude_hold", "heading_select"):
            if not isinstance(v, bool):
                raise UserInputError(f"{where}: {k} = {v!r}; allowed: true, false")
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise UserInputError(f"{where}: {k} = {v!r}; allowed: a finite number")  # NaN passes min/max
    if "altitude_ft" in table and not ALTITUDE_SELECT_FT[0] <= table["altitude_ft"] <= ALTITUDE_SELECT_FT[1]:
        raise UserInputError(f"{where}: altitude_ft = {table['altitude_ft']!r}; allowed: "
                             f"[{ALTITUDE_SELECT_FT[0]:g}, {ALTITUDE_SELECT_FT[1]:g}] ft")
    alt = None
    if table.get("altitude_hold", False) or "altitude_ft" in table:
        alt = AltitudeHold(altitude_ft=float(table["altitude_ft"]) if "altitude_ft" in table else None,
                           time_constant_s=float(table.get("altitude_time_constant_s", 8.0)),
                           gamma_max_rad=float(table.get("gamma_max_deg", 5.0)) * RAD_PER_DEG)
    hdg = None
    if table.get("heading_select", False):
        hdg = HeadingSelect(bank_max_rad=float(table.get("bank_max_deg", 30.0)) * RAD_PER_DEG,
                            capture_s=float(table.get("heading_capture_s", 2.0)))
    return alt, hdg


class GuidedLaw:
    """A host law with altitude hold/select and/or heading select in front of it (module docstring).

    Parameters
    ----------
    inner : object
        A host law (``state_names``, ``output_names``, ``initial_state()``, ``step(s, x, gamma_c, psi_c)``).
    altitude : AltitudeHold or None
    heading : HeadingSelect or None
    h0_ft : float
        Altitude at engagement (the hold target when ``altitude.altitude_ft`` is None), ft.
    psi0_rad : float
        Initial ground track (start of the ramped psi command), rad.

    The host reads ``config`` and ``nominal`` from the law; they are the inner law's.
    """

    def __init__(self, inner: Any, altitude: AltitudeHold | None, heading: HeadingSelect | None, h0_ft: float,
                 psi0_rad: float):
        self.inner = inner
        self.altitude = altitude
        self.heading = heading
        self.h_sel_ft = float(altitude.altitude_ft) if altitude and altitude.altitude_ft is not None else float(h0_ft)
        self.psi0_rad = float(psi0_rad)
        self.state_names = tuple(inner.state_names) + ("psi_select_cmd_rad",)
        self.output_names = tuple(inner.output_names) + ("gamma_guidance_cmd_rad", "psi_guidance_cmd_rad")
        for attr in ("config", "nominal", "trim", "limits"):
            if hasattr(inner, attr):
                setattr(self, attr, getattr(inner, attr))

    def initial_state(self) -> tuple[float, ...]:
        return tuple(self.inner.initial_state()) + (self.psi0_rad,)

    def step(self, s: tuple[float, ...], x: tuple[float, ...], gamma_cmd_rad: float,
             psi_cmd_rad: float) -> tuple[tuple, tuple]:
        """Pure: the inner law with the guidance commands. Returns ``(outputs, state_dot)``."""
        vt, h = s[10], s[11]
        if self.altitude is not None:
            a = self.altitude
            gamma_cmd_rad = altitude_gamma_cmd_rad(h, self.h_sel_ft, vt, a.time_constant_s, a.gamma_max_rad)
        psi_c = x[-1]
        if self.heading is not None:
            hs = self.heading
            psi_dot = heading_select_rate_rad_s(psi_c, psi_cmd_rad, vt, hs.bank_max_rad, hs.capture_s)
        else:
            psi_c, psi_dot = psi_cmd_rad, 0.0
        out, xd = self.inner.step(s, x[:-1], gamma_cmd_rad, psi_c)
        return tuple(out) + (gamma_cmd_rad, psi_c), tuple(xd) + (psi_dot,)
