"""The seeded random draw of one campaign flight.

:func:`draw` is a pure function of ``(spec, index)``: the generator is ``numpy.random.default_rng([seed, index])``,
so flight ``index`` gets the same perturbations whichever worker flies it, in whatever order, and on ``--resume``.

What is drawn (the campaign file's ``[perturbations]``, :mod:`autopilot.campaign.spec`):

* ``derivative_factors``: every stability and control derivative of the law's model (all fields of
  :class:`~autopilot.models.derivatives.Derivatives` except the trim quantities ``alpha0_rad``, ``V0_fps``,
  ``g_ftps2``) multiplied by its own ``U(1 - e, 1 + e)``;
* turbulence: JSBSim ``atmosphere/turb-type`` and MIL-F-8785C severity (fixed by the file), and a per-flight
  ``turbulence_seed`` for ``atmosphere/randomseed``;
* steady wind: speed ``U(0, wind_kt)`` from a direction ``U(0, 360)`` deg (meteorological: where it blows from);
* sensor noise (1-sigma per signal class) with a per-flight ``noise_seed``, and the delay (fixed);
* initial condition: altitude, speed and heading offsets ``U(-s, s)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from autopilot.campaign.spec import CampaignSpec
from autopilot.models.derivatives import Derivatives

NOT_SCALED: frozenset[str] = frozenset({"alpha0_rad", "V0_fps", "g_ftps2"})
SCALED_DERIVATIVES: tuple[str, ...] = tuple(n for n in Derivatives.field_names() if n not in NOT_SCALED)
"""The derivatives a campaign scales (in :meth:`Derivatives.field_names` order)."""


@dataclass(frozen=True)
class Draw:
    """The perturbations of one flight (units in the names)."""

    index: int
    flight_index: int
    """Which flight file of the campaign (0-based)."""
    derivative_factors: dict[str, float] = field(default_factory=dict)
    wind_speed_kt: float = 0.0
    wind_from_deg: float = 0.0
    turbulence: str = "none"
    turbulence_model: str = "milspec"
    turbulence_seed: int = 0
    noise: dict[str, float] = field(default_factory=dict)
    noise_seed: int = 0
    sensor_delay_s: float = 0.0
    d_altitude_ft: float = 0.0
    d_speed_kcas: float = 0.0
    d_heading_deg: float = 0.0

    def columns(self) -> dict[str, Any]:
        """Flat record for the results table (``factor_<name>`` per derivative)."""
        out: dict[str, Any] = {"index": self.index, "flight_index": self.flight_index,
                               "wind_speed_kt": self.wind_speed_kt, "wind_from_deg": self.wind_from_deg,
                               "turbulence": self.turbulence, "sensor_delay_s": self.sensor_delay_s,
                               "d_altitude_ft": self.d_altitude_ft, "d_speed_kcas": self.d_speed_kcas,
                               "d_heading_deg": self.d_heading_deg}
        out.update({f"factor_{k}": v for k, v in self.derivative_factors.items()})
        return out


def draw(spec: CampaignSpec, index: int) -> Draw:
    """The perturbations of draw ``index`` (0 .. ``spec.n_draws - 1``); flight file ``index // n_per_flight``."""
    rng = np.random.default_rng([spec.seed, index])
    p = spec.perturbations
    e = p.derivative_error
    u = rng.uniform(1.0 - e, 1.0 + e, size=len(SCALED_DERIVATIVES))
    factors = {n: float(v) for n, v in zip(SCALED_DERIVATIVES, u)} if e > 0 else {}
    wind = float(rng.uniform(0.0, p.wind_kt)) if p.wind_kt > 0 else 0.0
    wind_dir = float(rng.uniform(0.0, 360.0))
    seeds = rng.integers(1, 2 ** 31 - 1, size=2)
    ini = p.initial
    offs = [float(rng.uniform(-ini[k], ini[k])) if ini.get(k, 0.0) > 0 else 0.0
            for k in ("altitude_ft", "speed_kcas", "heading_deg")]
    return Draw(index=index, flight_index=index // spec.n_per_flight, derivative_factors=factors,
                wind_speed_kt=wind, wind_from_deg=wind_dir if wind > 0 else 0.0, turbulence=p.turbulence,
                turbulence_model=p.turbulence_model, turbulence_seed=int(seeds[0]), noise=dict(p.sensor_noise),
                noise_seed=int(seeds[1]), sensor_delay_s=p.sensor_delay_s, d_altitude_ft=offs[0],
                d_speed_kcas=offs[1], d_heading_deg=offs[2])
