"""The measured-acceleration (incremental) option on JSBSim: the sensors and the wrapper around a decoupling law.

:class:`IncrementalLaw` wraps a host law (the direct law or the two-loop law, in a configuration with
``alpha_dot = "measured"``) with the pure pieces of :mod:`autopilot.laws.common.incremental`:

* it reads JSBSim's angular accelerations ``accelerations/qdot-rad_sec2``, ``accelerations/pdot-rad_sec2`` and the
  aerodynamic lift ``forces/fwz-aero-lbs`` (JSBSim: +L, measured 1873 lbf at the c172p trim, weight 1880) with
  ``inertia/mass-slugs`` (the accelerometer's normal load less thrust), behind white noise (1-sigma ``accel_noise_rad_s2`` on each angular acceleration, ``load_noise_fps2`` on
  L/m) and the campaign's transport delay, seeded;
* the law sees the snapshot with ``alpha_dot = q - q_w_measured``, so its q_w and det D come from the measured
  lift (``lift``);
* the law's elevator and aileron get the filtered moment residual added (``moments``), computed on the
  surfaces the wrapper commanded (delayed like the accelerations, so both describe the same instant), then
  clipped to the throws.

The wrapper's two filter states are appended to the law's controller state (``indi_de_rad``, ``indi_da_rad``).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

from autopilot.laws.common.incremental import IncrementalConfig, MomentResidual, measured_q_w

ACCEL_PATHS: tuple[str, ...] = ("accelerations/qdot-rad_sec2", "accelerations/pdot-rad_sec2",
                                "forces/fwz-aero-lbs", "inertia/mass-slugs")


class IncrementalLaw:
    """``inner`` in its measured-acceleration form (module docstring)."""

    def __init__(self, inner: Any, fdm: Any, config: IncrementalConfig | None = None,
                 accel_noise_rad_s2: float = 0.0, load_noise_fps2: float = 0.0, delay_s: float = 0.0,
                 dt_s: float = 1.0 / 120.0, seed: int = 0):
        self.inner = inner
        self.cfg = config or IncrementalConfig()
        self.state_names = tuple(inner.state_names) + ("indi_de_rad", "indi_da_rad")
        self.output_names = tuple(inner.output_names)
        law = getattr(inner, "law", None)
        constants = getattr(law, "constants", None) or inner.nominal.ideal(rudder="yaw-moment")
        self.res = MomentResidual(constants)
        self.gV = constants.g_over_V
        self._read = tuple(fdm.node(p).get_double_value for p in ACCEL_PATHS)
        self._sigma = np.array([accel_noise_rad_s2, accel_noise_rad_s2, load_noise_fps2])
        self._noisy = bool(np.any(self._sigma > 0))
        self._rng = np.random.default_rng(seed)
        frames = int(round(delay_s / dt_s)) if delay_s > 0 else 0
        self._line: deque | None = deque(maxlen=frames + 1) if frames else None
        self._frames = frames
        t = inner.trim
        self._trim = (t.elevator_rad, t.aileron_rad)
        self._applied = self._trim
        self._n_inner = len(inner.state_names)

    def __getattr__(self, name: str) -> Any:   # config, nominal, trim, limits, selection, ... of the law
        if name == "inner":
            raise AttributeError(name)
        return getattr(self.inner, name)

    def initial_state(self):
        return tuple(self.inner.initial_state()) + (0.0, 0.0)

    def _measure(self) -> tuple[float, float, float, float, float]:
        qd, pd, fwz, m = (r() for r in self._read)
        sample = [qd, pd, fwz / m]
        if self._noisy:
            sample = (np.asarray(sample) + self._rng.standard_normal(3) * self._sigma).tolist()
        sample = tuple(sample) + self._applied
        if self._line is not None:
            if not self._line:
                for _ in range(self._frames):
                    self._line.append(sample)
            self._line.append(sample)
            sample = self._line[0]
        return sample

    def step(self, s, x, gamma_cmd_rad, psi_cmd_rad):
        qd, pd, lift_per_mass, de_app, da_app = self._measure()
        cfg = self.cfg
        phi, p, q, vt = s[0], s[1], s[2], s[10]
        q_w = measured_q_w(lift_per_mass, 1.0, vt, phi, self.gV)
        if cfg.lift:
            s = s[:5] + (q - q_w,) + s[6:]
        else:
            q_w = q - s[5]
        n = self._n_inner
        out, xd = self.inner.step(s, x[:n], gamma_cmd_rad, psi_cmd_rad)
        c_e, c_a = x[n], x[n + 1]
        if cfg.moments:
            r_e, r_a = self.res.residual(q_w, q, p, phi, de_app - self._trim[0], da_app - self._trim[1], qd, pd)
            w = cfg.filter_rad_s
            dc = (w * (r_e - c_e), w * (r_a - c_a))
            lim = self.inner.limits
            e = min(max(out[0] + c_e, lim[0].min_rad), lim[0].max_rad)
            a = min(max(out[1] + c_a, lim[1].min_rad), lim[1].max_rad)
            if math.isfinite(e) and math.isfinite(a):
                out = (e, a) + tuple(out[2:])
        else:
            dc = (0.0, 0.0)
        self._applied = (out[0], out[1])
        return out, tuple(xd) + dc
