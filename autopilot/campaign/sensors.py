"""The measurement chain of a campaign flight: white Gaussian noise and a transport delay on the signals a law
measures, between the host's snapshot and the law.

:class:`SensedLaw` wraps any host law (the interface of :mod:`autopilot.host.flight`). It is the *sensor*, not a
control law: it holds a seeded generator and a delay line (a ring buffer of past snapshots), so it is stateful by
nature; the law behind it stays pure. The host logs the true aircraft state, so the metrics measure the aircraft,
not the sensors. The unwrapped ground track gets the angle noise like the other angles; the altitude gets
``h_ft`` noise.

Signal classes (snapshot order :data:`autopilot.laws.paper.six_dof.SNAPSHOT_NAMES`): angles phi, alpha, beta,
gamma, psi (``angles_deg``); rates p, q, r, alpha_dot, beta_dot (``rates_deg_s``); ``vt_fps``; ``h_ft``.
"""

from __future__ import annotations

import math
import operator
from collections import deque
from typing import Any

import numpy as np

from autopilot.conventions import RAD_PER_DEG
from autopilot.laws.interface import LawWrapper

_CLASS_OF: tuple[str, ...] = ("angles_deg", "rates_deg_s", "rates_deg_s", "rates_deg_s", "angles_deg",
                              "rates_deg_s", "angles_deg", "rates_deg_s", "angles_deg", "angles_deg", "vt_fps",
                              "h_ft")
"""Noise class of each snapshot entry."""
_TO_INTERNAL: dict[str, float] = {"angles_deg": RAD_PER_DEG, "rates_deg_s": RAD_PER_DEG, "vt_fps": 1.0,
                                  "h_ft": 1.0}


class SensedLaw(LawWrapper):
    """``inner`` behind noise (1-sigma per class, ``noise``) and a delay of ``delay_s`` (whole frames of ``dt_s``).

    The first ``delay`` frames see the first snapshot (the sensor starts settled at trim). Every other attribute is
    the wrapped law's (:class:`~autopilot.laws.interface.LawWrapper`): e.g. ``follows_reference``, without which
    the classical baseline behind sensors got the loss-of-control monitor's tracking stops meant for laws that
    follow the Eq. 31 reference (c172p moderate campaign: 0 of 25 completed).
    """

    def __init__(self, inner: Any, noise: dict[str, float], noise_seed: int, delay_s: float, dt_s: float,
                 block: int = 4096):
        super().__init__(inner)
        self.sigma = np.array([noise.get(c, 0.0) * _TO_INTERNAL[c] for c in _CLASS_OF])
        self._noisy = bool(np.any(self.sigma > 0))
        self._rng = np.random.default_rng(noise_seed)
        self._block = block
        self._buf: list = []
        self._i = 0
        self.delay_frames = int(round(delay_s / dt_s)) if delay_s > 0 else 0
        self._line: deque | None = deque(maxlen=self.delay_frames + 1) if self.delay_frames else None

    def _noise(self) -> list[float]:
        # a block of rows as Python floats: the per-frame sum is then 12 float additions, not a numpy round trip
        # (the same IEEE double sums, so the same floats; 2 us of the campaign's 17-us frame)
        if self._i >= len(self._buf):
            self._buf = (self._rng.standard_normal((self._block, len(_CLASS_OF))) * self.sigma).tolist()
            self._i = 0
        n = self._buf[self._i]
        self._i += 1
        return n

    def measure(self, s: tuple[float, ...]) -> tuple[float, ...]:
        """The measured snapshot for the true snapshot ``s`` (advances the noise and the delay line)."""
        if self._noisy:
            n = self._noise()
            if len(s) != len(n):
                raise ValueError(f"snapshot of {len(s)} signals; the sensors measure {len(n)}")
            s = tuple(map(_add, s, n))
        line = self._line
        if line is not None:
            if not line:
                line.extend([s] * self.delay_frames)
            line.append(s)
            s = line[0]
        return s

    def step(self, s, x, gamma_cmd_rad, psi_cmd_rad):
        m = self.measure(s)
        if not all(map(_isfinite, m)):
            m = s
        return self.inner.step(m, x, gamma_cmd_rad, psi_cmd_rad)


_add = operator.add
_isfinite = math.isfinite
