"""Units, frames, angle order, surface signs and the paper's sign conventions, in one place.

Everything in this package follows the rules below. Each rule that can be wrong in code is pinned by a test
(``tests/test_derivatives.py`` for the pure rules, the identification tests for the JSBSim surface signs).

Units
-----
* Internally: radians, seconds, radians per second. Feet and feet per second where JSBSim speaks them
  (altitude ``_ft``, true airspeed ``_fps``); calibrated airspeed in knots (``_kcas``/``_kts``) only at the user
  boundary (flight files, CLI). Every variable and column carries its unit in its name: ``phi_rad``,
  ``q_rad_s``, ``vt_fps``, ``h_ft``, ``elevator_cmd_norm``.
* Normalized JSBSim commands (``fcs/*-cmd-norm``) are dimensionless, suffix ``_norm``; surface deflections are
  radians, suffix ``_rad``.
* Control derivatives and the law's surface outputs are per unit of the surface POSITION the host measures
  (``SurfaceConfig.position_rad``: rad; on a model whose aerodynamics reads normalized positions only, e.g. the
  T38, ``position_norm``: ``control_unit = "norm-position"``), never per unit command. Identification divides
  JSBSim's B (per ``fcs/*-cmd-norm``) by the surface gain d(position)/d(command) measured at trim, and the host
  divides the law's outputs by the same gain to write the commands, so the two agree whatever the FCS gain
  (T38 aileron 0.862 position per command at 10000 ft / 350 KCAS). ``control_unit = "cmd-norm"`` (derivatives
  per command with the gains taken as 1, identifications before this rule) is refused: re-identify.

Frames and angles
-----------------
* Earth frame: flat, non-rotating, north-east-down (NED) for the guidance quantities.
* Body frame: x forward, y right wing, z down. Body rates p (roll), q (pitch), r (yaw), right-handed.
* Euler angles: 3-2-1 (ZYX) order, psi (heading) then theta (pitch) then phi (bank). phi > 0 is right wing down.
* Flight-path angles (the paper's outputs): gamma (vertical flight-path angle, > 0 climbing) and psi (horizontal
  flight-path angle, the ground track, > 0 clockwise from north seen from above). On JSBSim psi is
  ``flight-path/psi-gt-rad`` (0..2 pi); every psi error is wrapped to [-pi, pi) with :func:`wrap_pi`.
* Wind-referenced rates (Eq. A3): ``q_w = q - alpha_dot`` and ``r_w = r - alpha0 * p + beta_dot``; they are the
  components of the flight-path angular velocity perpendicular to and along the wings (Eq. A2):
  ``gamma_dot = q_w cos(phi) - r_w sin(phi)``, ``psi_dot = q_w sin(phi) + r_w cos(phi)``.

Surface signs (JSBSim convention, used unchanged)
-------------------------------------------------
* Elevator: positive ``fcs/elevator-cmd-norm`` is trailing edge down, which pitches the nose down on every model
  tested (M_de < 0 in the paper's A1d form ``q_dot = ... + M_de de``).
* Aileron and rudder: the sign of L_da, N_dr (roll and yaw per unit command) is measured from each model's
  linearization, recorded with its identified derivatives and pinned per aircraft by the identification tests;
  no control law assumes it. On all four reference models (f16, c172p, 737, T38) a positive aileron command rolls
  right (L_da > 0) and a positive rudder command yaws the nose left (N_dr < 0).
* Signs of the lift control derivative differ between models (Z_de > 0 on the f16 model, < 0 on c172p, 737,
  T38); every sign used by a control law comes from identification.

The paper's sign conventions (Eqs. A1, see ``../shared/paper/ERRATA.md``)
-------------------------------------------------------------------------
* A1a ``beta_dot = -r + alpha0 p + (g/V0) sin(phi) + [Y_dr dr - Y_betadot beta_dot - Y_p p - Y_r r - Y_beta beta]``
  so Y_beta > 0 when side force opposes sideslip.
* A1b ``alpha_dot = q - Z_alpha alpha - (g/V0)(1 - cos(phi)) + Z_de de``  so Z_alpha > 0 for a lifting wing.
* A1c ``p_dot = L_p p + L_r r + L_da da + [L_betadot beta_dot + L_beta beta + L_rdot r_dot + L_dr dr]``
  (L_p < 0 for roll damping).
* A1d ``q_dot = -M_q q - M_alpha alpha - M_alphadot alpha_dot + M_de de``: M_q, M_alpha, M_alphadot are
  POSITIVE for a stable aircraft (note the minus signs).
* A1e ``r_dot = N_r r + N_p p + N_beta beta + N_betadot beta_dot + N_pdot p_dot + N_dr dr + N_da da``
  (N_beta > 0 for weathercock stability, N_r < 0 for yaw damping).
* The barred (ideal-model) constants of A6 and A7 are written in the paper's own form, e.g.
  ``q_dot = Mbar_q q + Mbar_qw q_w + Mbar_phi (cos(phi) - 1) + Mbar_de de`` (Eq. 16, second row), where
  Mbar_q < 0 for a damped aircraft.
* Zero-g singularity of the outer loop (Theorem 1 on Eq. 24): ``det D = -(q_w + (g/V0) cos(phi))``, zero when the
  normal load factor ``(V0 q_w + g cos(phi)) / g`` is zero.
"""

from __future__ import annotations

import math

G_FTPS2: float = 32.174
"""Standard gravity in ft/s^2 (JSBSim's value)."""

FT_PER_M: float = 1.0 / 0.3048
KT_TO_FPS: float = 1.6878098571011957
"""One knot in ft/s."""

LB_PER_KG: float = 1.0 / 0.45359237
"""Pounds (mass) per kilogram: JSBSim's conversion of a ``unit="KG"`` XML value (``FGXMLElement``, 1 lb =
0.45359237 kg exactly)."""

FTLBF_S_PER_HP: float = 550.0
"""Power: ft*lbf/s per horsepower (JSBSim's ``hptoftlbssec``)."""

DEG_PER_RAD: float = 180.0 / math.pi
RAD_PER_DEG: float = math.pi / 180.0

NORM_POSITION: str = "norm-position"
"""``control_unit`` of derivatives per unit of normalized surface position (models without a deflection in rad)."""

EULER_ORDER: str = "ZYX"
"""psi (heading), then theta (pitch), then phi (bank)."""


def rough_tas_fps(altitude_ft: float, speed_kcas: float) -> float:
    """A rough true airspeed (ft/s) of a calibrated airspeed: ``V_c / sqrt(sigma)``, the density ratio of the
    standard atmosphere's troposphere ``sigma = (1 - 6.8756e-6 h)^4.2559`` (h in ft, held at 36089 ft, floored at
    1e-3), compressibility left out. For choosing command rates (the bank a psi rate asks for) before a trim; a
    flight's own airspeed is JSBSim's."""
    sigma = (1.0 - 6.8756e-6 * min(altitude_ft, 36089.0)) ** 4.2559
    return speed_kcas * KT_TO_FPS * math.sqrt(1.0 / max(1e-3, sigma))


def wrap_pi(angle_rad: float) -> float:
    """Wrap an angle to [-pi, pi) rad. Used for every psi error (JSBSim's ground track is 0..2 pi)."""
    return (angle_rad + math.pi) % (2.0 * math.pi) - math.pi


def load_factor(q_w_rad_s: float, phi_rad: float, vt_fps: float, g_ftps2: float = G_FTPS2) -> float:
    """Normal load factor perpendicular to the wings, ``(V q_w + g cos(phi)) / g`` (1 in level flight).

    Its zero set is the outer loop's decoupling singularity (Theorem 1 applied to Eq. 24).
    """
    return (vt_fps * q_w_rad_s + g_ftps2 * math.cos(phi_rad)) / g_ftps2
