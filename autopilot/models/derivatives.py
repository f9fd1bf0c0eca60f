"""The paper's normalized stability derivatives (Eqs. A1) and the ideal-model constants (Eqs. A6, A7).

This record is the interface between identification (which produces it from JSBSim) and the aircraft models and
control laws (which consume it). Every value is in the paper's sign convention (see :mod:`autopilot.conventions`):

* A1a ``beta_dot = -r + alpha0 p + (g/V0) sin(phi) + [Y_dr dr - Y_betadot beta_dot - Y_p p - Y_r r - Y_beta beta]``
* A1b ``alpha_dot = q - Z_alpha alpha - (g/V0)(1 - cos(phi)) + Z_de de``
* A1c ``p_dot = L_p p + L_r r + L_da da + [L_betadot beta_dot + L_beta beta + L_rdot r_dot + L_dr dr]``
* A1d ``q_dot = -M_q q - M_alpha alpha - M_alphadot alpha_dot + M_de de``
* A1e ``r_dot = N_r r + N_p p + N_beta beta + N_betadot beta_dot + N_pdot p_dot + N_dr dr + N_da da``

Units (field names keep the paper's symbols; the unit of each is in :data:`UNITS`): rates in rad/s, angles in
rad, surfaces in rad of deflection, V0 in ft/s, g in ft/s^2.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from autopilot.conventions import G_FTPS2
from autopilot.errors import UserInputError
from autopilot.files import read_data_file

UNITS: dict[str, str] = {
    "Z_alpha": "1/s", "Z_de": "1/s", "M_q": "1/s", "M_alpha": "1/s^2", "M_alphadot": "1/s", "M_de": "1/s^2",
    "Y_beta": "1/s", "Y_betadot": "-", "Y_p": "-", "Y_r": "-", "Y_dr": "1/s",
    "L_beta": "1/s^2", "L_betadot": "1/s", "L_p": "1/s", "L_r": "1/s", "L_rdot": "-", "L_da": "1/s^2",
    "L_dr": "1/s^2",
    "N_beta": "1/s^2", "N_betadot": "1/s", "N_p": "1/s", "N_pdot": "-", "N_r": "1/s", "N_da": "1/s^2",
    "N_dr": "1/s^2",
    "alpha0_rad": "rad", "V0_fps": "ft/s", "g_ftps2": "ft/s^2",
}
"""Unit of each field: per rad of surface deflection for control derivatives."""

MAX_ABS_BY_UNIT: dict[str, float] = {"1/s": 1e2, "1/s^2": 1e4, "-": 10.0, "rad": math.pi / 2, "ft/s": 5000.0,
                                     "ft/s^2": 100.0}
"""Largest magnitude a derivative file may hold, by unit (:meth:`Derivatives.from_mapping` refuses more).

The bounds are about 10x beyond any rigid-body aircraft and below what the 120 Hz integration can represent:
a 1/s derivative of 100 is a first-order mode of 10 ms (about one JSBSim step; the largest committed one is the
c172p's L_p, 6.7 1/s); a 1/s^2 derivative of 1e4 is a natural frequency of 100 rad/s (16 Hz; the largest committed
is the c172p's M_alpha, 40 1/s^2, 6.3 rad/s), below the 377 rad/s Nyquist rate of 120 Hz. Dimensionless ratios
(Y_p, Y_r, L_rdot = I_xz/I_xx, N_pdot) stay below 10 (I_xz^2 < I_xx I_zz); |alpha0| <= 90 deg; V0 <= 5000 ft/s
(Mach 4.5); g <= 100 ft/s^2. A value past these is a typo or a unit error (``M_de = -1e300`` gives
eigenvalues of 1e150 1/s), not an aircraft."""


@dataclass(frozen=True)
class Derivatives:
    """Normalized dimensional stability derivatives of Eqs. A1 at one trim point (paper sign convention).

    Control derivatives are per radian of surface deflection. ``M_alphadot`` may be 0 with its effect folded into
    M_q, M_alpha and M_de (JSBSim's linearization returns the folded form); the barred constants of A7 do not change
    except Mbar_phi, see :meth:`ideal`.
    """

    Z_alpha: float
    Z_de: float
    M_q: float
    M_alpha: float
    M_de: float
    Y_beta: float
    Y_p: float
    Y_r: float
    Y_dr: float
    L_beta: float
    L_p: float
    L_r: float
    L_da: float
    L_dr: float
    N_beta: float
    N_p: float
    N_r: float
    N_da: float
    N_dr: float
    alpha0_rad: float
    V0_fps: float
    M_alphadot: float = 0.0
    Y_betadot: float = 0.0
    L_betadot: float = 0.0
    L_rdot: float = 0.0
    N_betadot: float = 0.0
    N_pdot: float = 0.0
    g_ftps2: float = G_FTPS2
    meta: dict[str, Any] = field(default_factory=dict, compare=False, hash=False)

    # ---------------------------------------------------------------- construction and files
    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """Names of the numeric fields, in declaration order."""
        return tuple(f.name for f in dataclasses.fields(cls) if f.name != "meta")

    @classmethod
    def from_mapping(cls, values: dict[str, Any], source: str = "derivatives") -> Derivatives:
        """Build from a mapping, rejecting unknown and missing keys with a message that names them."""
        names = cls.field_names()
        numeric = {k: v for k, v in values.items() if k != "meta"}
        unknown = sorted(set(numeric) - set(names))
        if unknown:
            raise UserInputError(f"{source}: unknown derivative {unknown[0]!r}; allowed: {', '.join(names)}")
        required = [f.name for f in dataclasses.fields(cls)
                    if f.name != "meta" and f.default is dataclasses.MISSING]
        missing = [k for k in required if k not in numeric]
        if missing:
            raise UserInputError(f"{source}: missing derivative {missing[0]!r}")
        out: dict[str, Any] = {}
        for k, v in numeric.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
                raise UserInputError(f"{source}: derivative {k!r} = {v!r} is not a finite number")
            out[k] = float(v)
            bound = MAX_ABS_BY_UNIT[UNITS[k]]
            if abs(out[k]) > bound:
                raise UserInputError(f"{source}: derivative {k!r} = {v!r} is physically absurd; allowed: "
                                     f"|{k}| <= {bound:g} {UNITS[k]} (see MAX_ABS_BY_UNIT)")
        if out["V0_fps"] <= 0:
            raise UserInputError(f"{source}: V0_fps = {out['V0_fps']!r} must be > 0")
        return cls(**out, meta=dict(values.get("meta", {})))

    @classmethod
    def load(cls, path: str | Path, point: int | None = None) -> Derivatives:
        """Read a derivative file (TOML or JSON).

        The file either holds the fields at top level / under ``[derivatives]``, or is an identification file
        with a list ``points`` whose entries each hold ``derivatives``; ``point`` picks one (default: the first).
        """
        path = Path(path)
        data = read_data_file(path, "derivative file")  # missing, folder, device, not UTF-8, bad syntax: one line
        if "points" in data:
            points = data["points"]
            idx = 0 if point is None else point
            if not 0 <= idx < len(points):
                raise UserInputError(f"{path}: point {idx} out of range 0..{len(points) - 1}")
            data = points[idx]
        if "derivatives" in data:
            values = dict(data["derivatives"])
            values.setdefault("meta", {k: v for k, v in data.items() if k != "derivatives" and
                                       isinstance(v, (str, int, float))})
            data = values
        return cls.from_mapping(data, source=str(path))

    def as_dict(self) -> dict[str, float]:
        """Numeric fields only, in declaration order."""
        return {k: getattr(self, k) for k in self.field_names()}

    def scaled(self, factors: dict[str, float]) -> Derivatives:
        """A copy with the named fields multiplied by the given factors (parameter offsets, campaigns)."""
        unknown = sorted(set(factors) - set(self.field_names()))
        if unknown:
            raise UserInputError(f"cannot scale unknown derivative {unknown[0]!r}")
        return dataclasses.replace(self, **{k: getattr(self, k) * f for k, f in factors.items()})

    # ---------------------------------------------------------------- ideal model
    @property
    def g_over_V(self) -> float:
        """g / V0 in 1/s."""
        return self.g_ftps2 / self.V0_fps

    def ideal(self, rudder: str = "auto") -> IdealConstants:
        """Constants of the ideal (zero-sideslip) aircraft, Eqs. 16-18 with A6-A9.

        Parameters
        ----------
        rudder : {"auto", "A4", "yaw-moment"}
            Which sideslip-nulling rudder the reduction assumes. ``"A4"`` is the paper's Eq. A4
            (``dr = (Y_p p + Y_r r + Y_beta beta) / Y_dr``) giving A6 as printed (errata applied); it divides by Y_dr
            and is undefined where Y_dr = 0 (737, T38). ``"yaw-moment"`` is a rudder loop that holds beta = 0
            through the yawing moment N_dr (see :meth:`_lateral_yaw_moment`). ``"auto"`` takes A4 when
            ``|Y_dr|`` is large enough to be well conditioned, else the yaw-moment form.
        """
        if rudder not in ("auto", "A4", "yaw-moment"):
            raise UserInputError(f"rudder form {rudder!r} unknown; allowed: auto, A4, yaw-moment")
        if rudder == "auto":
            rudder = "A4" if abs(self.Y_dr) > 1e-3 * max(abs(self.Y_beta), 1e-9) else "yaw-moment"
        if rudder == "A4":
            if self.Y_dr == 0.0:
                raise UserInputError("Eq. A4/A6 divide by Y_dr, which is 0 for this aircraft; "
                                     "use rudder='yaw-moment'")
            Lp, Lphi, Lda = self._lateral_A6()
        else:
            if self.N_dr == 0.0:
                raise UserInputError("yaw-moment rudder form divides by N_dr, which is 0 for this aircraft")
            Lp, Lphi, Lda = self._lateral_yaw_moment()
        Za, Zde, gV = self.Z_alpha, self.Z_de, self.g_over_V
        # Eq. A7 (derived in ERRATA.md by eliminating alpha with A1b and A3a).
        Mq = -self.M_q - self.M_alphadot
        Mqw = self.M_alphadot - self.M_alpha / Za
        Mphi = -gV * self.M_alpha / Za
        Mde = self.M_de - self.M_alpha * Zde / Za
        return IdealConstants(Z_alpha=Za, Z_de=Zde, Mbar_q=Mq, Mbar_qw=Mqw, Mbar_phi=Mphi, Mbar_de=Mde,
                              Lbar_p=Lp, Lbar_phi=Lphi, Lbar_da=Lda, g_over_V=gV, rudder_form=rudder)

    def _lateral_A6(self) -> tuple[float, float, float]:
        """Eq. A6 (errata: the second and later L's are L_rdot): (Lbar_p, Lbar_phi, Lbar_da)."""
        a0, gV = self.alpha0_rad, self.g_over_V
        Lrd = self.L_rdot
        Lphi = gV * (self.L_r + self.Y_r * self.L_dr / self.Y_dr + Lrd * (self.N_r + self.Y_r * self.N_dr / self.Y_dr))
        Lda = self.L_da + Lrd * self.N_da
        Lp = ((self.L_p + a0 * self.L_r) + Lrd * (self.N_p + a0 * self.N_r)
              + (self.Y_p + a0 * self.Y_r) * (self.L_dr + Lrd * self.N_dr) / self.Y_dr)
        return Lp, Lphi, Lda

    def _lateral_yaw_moment(self) -> tuple[float, float, float]:
        """Roll equation under a rudder that holds beta = beta_dot = 0 through the yawing moment.

        With beta = 0, A1a fixes the yaw rate kinematically: ``r = a p + b sin(phi)`` with
        ``a = (alpha0 - Y_p)/(1 + Y_r)``, ``b = (g/V0)/(1 + Y_r)`` (any side force of the rudder, Y_dr dr, is
        neglected here: this is the form for Y_dr = 0). The rudder then is whatever A1e needs,
        ``N_dr dr = r_dot - N_r r - N_p p - N_da da`` (L_rdot = N_pdot = 0, the JSBSim form), and A1c becomes, with
        ``r_dot = a p_dot + b p cos(phi)`` and cos(phi) ~ 1 in that one small term,
        ``kappa p_dot = [L_p - L_dr N_p/N_dr + a (L_r - L_dr N_r/N_dr) + b L_dr/N_dr] p
        + b (L_r - L_dr N_r/N_dr) sin(phi) + (L_da - L_dr N_da/N_dr) da``, ``kappa = 1 - a L_dr/N_dr``.
        """
        a = (self.alpha0_rad - self.Y_p) / (1.0 + self.Y_r)
        b = self.g_over_V / (1.0 + self.Y_r)
        ratio = self.L_dr / self.N_dr
        kappa = 1.0 - a * ratio
        Lr_eff = self.L_r - ratio * self.N_r
        Lp = (self.L_p - ratio * self.N_p + a * Lr_eff + b * ratio) / kappa
        Lphi = b * Lr_eff / kappa
        Lda = (self.L_da - ratio * self.N_da) / kappa
        return Lp, Lphi, Lda


@dataclass(frozen=True)
class IdealConstants:
    """Constants of the ideal aircraft, Eq. 16 (bars omitted there): the numbers every control law uses.

    ``q_w_dot = Z_alpha (q - q_w) - Z_de de_dot + (g/V0) p sin(phi)``;
    ``q_dot = Mbar_q q + Mbar_qw q_w + Mbar_phi (cos(phi) - 1) + Mbar_de de``;
    ``p_dot = Lbar_p p + Lbar_phi sin(phi) + Lbar_da da``.
    """

    Z_alpha: float
    Z_de: float
    Mbar_q: float
    Mbar_qw: float
    Mbar_phi: float
    Mbar_de: float
    Lbar_p: float
    Lbar_phi: float
    Lbar_da: float
    g_over_V: float
    rudder_form: str = "A4"

    def as_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "rudder_form"}
