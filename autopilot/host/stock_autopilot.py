"""JSBSim's own autopilot, driven through its ``ap/`` properties, as a law of the host's flight runner.

Some JSBSim aircraft ship an autopilot in their XML. The c172x one (``aircraft/c172x/c172ap.xml``, see
``../shared/JSBSIM-NOTES.md``) has a heading hold (heading error clipped to +-30 deg, lagged, as the bank command
of a roll PID: ``ap/heading_hold``, ``ap/heading_setpoint`` in deg of *true heading*) and an altitude hold (PI on the
climb rate commanded from the altitude error: ``ap/altitude_hold``, ``ap/altitude_setpoint`` in ft *above ground*),
with no pitch compensation for bank. Their outputs ``ap/elevator_cmd`` and ``ap/aileron_cmd`` are summed with the
pilot commands inside the stock FCS.

:class:`StockAutopilotLaw` makes that autopilot fly a flight file on the host (:func:`autopilot.host.flight.fly`):

* surfaces: the trim positions, held (the FCS adds the autopilot's outputs on top; the rudder is free of it);
* throttle: the same autothrottle as the other laws (:mod:`autopilot.laws.common.autothrottle`; c172ap has no airspeed
  channel);
* ``ap/heading_setpoint`` = the flight file's psi command in deg (0..360), ``ap/altitude_setpoint`` = the altitude
  the gamma command gives, ``h0 + integral(V sin(gamma_c))``, minus the terrain elevation; both written each frame
  through the host's ``property_outputs``.

The hold switches are set once, after the trim (:func:`prepare`), so the autopilot's integrators start at zero.
Nothing here imports jsbsim: everything goes through :class:`~autopilot.host.jsbsim_adapter.FDM`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from autopilot.conventions import DEG_PER_RAD
from autopilot.errors import UserInputError
from autopilot.laws.common.autothrottle import Autothrottle, AutothrottleGains

STOCK_AUTOPILOTS: dict[str, dict[str, str]] = {
    "c172x": {"heading_hold": "ap/heading_hold", "heading_setpoint_deg": "ap/heading_setpoint",
              "altitude_hold": "ap/altitude_hold", "altitude_setpoint_ft_agl": "ap/altitude_setpoint"},
}
"""Base JSBSim aircraft with a stock heading + altitude autopilot, and its interface properties."""

OUTPUT_NAMES: tuple[str, ...] = ("elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd_norm",
                                 "ap_heading_setpoint_deg", "ap_altitude_setpoint_ft")
STATE_NAMES: tuple[str, ...] = ("altitude_cmd_ft", "throttle_int_norm")


def stock_autopilot_for(base: str) -> dict[str, str] | None:
    """The ``ap/`` interface of aircraft ``base`` (its JSBSim name), or None if it ships none we drive."""
    return STOCK_AUTOPILOTS.get(base)


@dataclass(frozen=True)
class StockConfig:
    """What the host reads from ``law.config``: the Eq. 31 reference the metrics measure against."""

    reference: tuple[tuple[float, float, float], tuple[float, float, float]] = ((6.0, 12.0, 8.0), (3.0, 3.0, 1.0))
    autothrottle_gains: AutothrottleGains = field(default_factory=AutothrottleGains)

    def reference_coefficients(self):
        return self.reference


class StockAutopilotLaw:
    """Trim surfaces + autothrottle + the ``ap/`` setpoints from the commands (module docstring)."""

    state_names = STATE_NAMES
    output_names = OUTPUT_NAMES

    def __init__(self, trim, h0_ft: float, terrain_ft: float, interface: dict[str, str],
                 config: StockConfig | None = None):
        self.trim = trim
        self.config = config or StockConfig()
        self.h0_ft = float(h0_ft)
        self.terrain_ft = float(terrain_ft)
        self.property_outputs = {"ap_heading_setpoint_deg": interface["heading_setpoint_deg"],
                                 "ap_altitude_setpoint_ft": interface["altitude_setpoint_ft_agl"]}
        self.autothrottle = Autothrottle(self.config.autothrottle_gains, trim.vt_fps)

    def initial_state(self) -> tuple[float, ...]:
        return (self.h0_ft, self.trim.throttle_norm)

    def step(self, s, x, gamma_cmd_rad: float, psi_cmd_rad: float):
        """Pure: ``(outputs, state_dot)``; the setpoints are outputs the host writes to ``ap/``."""
        vt = s[10]
        h_cmd, thr_int = x
        thr, thr_dot = self.autothrottle.step(vt, thr_int)
        t = self.trim
        hdg = (psi_cmd_rad * DEG_PER_RAD) % 360.0
        out = (t.elevator_rad, t.aileron_rad, t.rudder_rad, thr, hdg, h_cmd - self.terrain_ft)
        return out, (vt * math.sin(gamma_cmd_rad), thr_dot)


def prepare(plan, fdm=None, config: StockConfig | None = None, variant: str | None = None):
    """Load the aircraft (``variant``: None = its configured one), trim through :func:`autopilot.host.flight.prepare`
    with :class:`StockAutopilotLaw`, then engage the heading and altitude holds.

    The variant's FCS must sum ``ap/elevator_cmd`` and ``ap/aileron_cmd`` into the surfaces: the ``original`` does
    (stock FCS); the c172x ``bare`` variant keeps them in its generated chains (``jsbsim_models/c172x/config.toml``).
    Measured on c172x turn90 (100 KCAS, 4000 ft, 5.9 deg/s): altitude deviation 25.7 ft on ``bare``, 55.0 ft on
    ``original``, of which 48 ft also appear in straight flight with no turn (the stock elevator actuator - lag,
    0.002 rad bias, 0.05 rad hysteresis, bypassed during the trim - leaves the trim on its first frames and the
    autopilot's climb-rate PI is slow to recover); 7.8 ft in straight flight on ``bare``.

    Raises
    ------
    UserInputError
        The aircraft ships no autopilot this driver knows (the message lists those it does).
    """
    from autopilot.host import flight
    from autopilot.host.jsbsim_adapter import FDM, resolve_config
    from autopilot.host.variants import MODELS_DIR

    cfg = resolve_config(plan.aircraft)
    iface = stock_autopilot_for(cfg.base)
    if iface is None:
        raise UserInputError(f"aircraft {plan.aircraft!r} (JSBSim {cfg.base!r}) ships no stock autopilot driven "
                             f"here; allowed: {', '.join(sorted(STOCK_AUTOPILOTS))}")
    fdm = fdm or FDM(plan.aircraft, variant=variant, dt_s=plan.dt_s)
    for path in iface.values():
        fdm.node(path)
    for path in (iface["heading_hold"], iface["altitude_hold"]):
        fdm.set(path, 0.0)
    stored = MODELS_DIR / plan.aircraft / "derivatives.toml"
    if plan.derivatives == "auto" and stored.is_file():
        plan = replace(plan, derivatives=str(stored))  # not used by this law; skips an identification

    def make(_nominal, trim, _limits, *_rest):
        terrain = fdm.get("position/terrain-elevation-asl-ft") if fdm.has_property(
            "position/terrain-elevation-asl-ft") else 0.0
        return StockAutopilotLaw(trim, plan.altitude_ft, terrain, iface, config)

    host = flight.prepare(plan, fdm=fdm, law_factory=make)
    fdm.set(iface["heading_setpoint_deg"], plan.heading_deg % 360.0)
    fdm.set(iface["altitude_setpoint_ft_agl"], fdm.get("position/h-agl-ft"))
    fdm.set(iface["heading_hold"], 1.0)
    fdm.set(iface["altitude_hold"], 1.0)
    host.law.h0_ft = float(fdm.get("position/h-sl-ft"))
    return host


__all__ = ["StockAutopilotLaw", "StockConfig", "prepare", "stock_autopilot_for", "STOCK_AUTOPILOTS"]
