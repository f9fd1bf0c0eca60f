"""The one frame stepper of the flight loop and the plugin (autopilot.host.frame), without JSBSim: fake property
readers and writers, a law that records what it is given. Checks the ground-track unwrap across 0/2 pi, the
command arithmetic with and without the plugin's offsets, the throttles and property outputs, the sideslip
fade-in (the law sees the faded sideslip, the caller gets the measured one) and the Euler step."""

from __future__ import annotations

import math

import pytest

from autopilot.host.frame import SIGNAL_PATHS, SNAPSHOT_SIGNALS, frame_stepper, unwrap_start
from autopilot.laws.interface import SNAPSHOT_NAMES


class Fake:
    def __init__(self):
        self.values = {n: 0.1 * (i + 1) for i, n in enumerate(SNAPSHOT_SIGNALS)}
        self.written: list[tuple[str, float]] = []
        self.seen: list[tuple] = []

    def reads(self):
        return [(lambda n=n: self.values[n]) for n in SNAPSHOT_SIGNALS]

    def writer(self, name):
        return lambda v: self.written.append((name, v))

    def step(self, s, x, g, p):
        self.seen.append((s, x, g, p))
        return (0.5, -0.25, 0.125, 0.75, 9.0), (1.0, -2.0)


def test_snapshot_order_is_the_laws():
    assert SNAPSHOT_SIGNALS == tuple(SNAPSHOT_NAMES) and set(SNAPSHOT_SIGNALS) <= set(SIGNAL_PATHS)


def _stepper(fake, **kw):
    return frame_stepper(fake.reads(), fake.step, [fake.writer(a) for a in "ear"],
                         [fake.writer("t0"), fake.writer("t1")], (2.0, 4.0, 8.0), n_states=2, dt_s=0.01,
                         psi_rad=unwrap_start(0.0, fake.values["psi_rad"]),
                         psi_raw_prev_rad=fake.values["psi_rad"], **kw)


def test_track_unwrap_commands_throttles_and_euler():
    f = Fake()
    advance, state = _stepper(f, property_writes=[(4, f.writer("prop"))])
    f.values["psi_rad"] = 2 * math.pi - 0.1
    advance((0.0, 0.0), 0.0, 0.0)
    assert state()[0] == pytest.approx(-0.1, abs=1e-12)        # the short way round, not +2 pi - 0.1
    f.values["psi_rad"] = 0.2                                   # across 2 pi -> 0
    f.written.clear()
    snap, out, x_next, ce, ca, cr = advance((1.0, 1.0), 0.3, 0.4)
    assert snap[9] == pytest.approx(0.2, abs=1e-12) and f.seen[-1][0] == snap
    assert f.seen[-1][1:] == ((1.0, 1.0), 0.3, 0.4)
    assert (ce, ca, cr) == (0.5 * 2.0, -0.25 * 4.0, 0.125 * 8.0)
    assert f.written == [("e", ce), ("a", ca), ("r", cr), ("t0", 0.75), ("t1", 0.75), ("prop", 9.0)]
    assert x_next == (1.0 + 0.01 * 1.0, 1.0 + 0.01 * -2.0)


def test_plugin_offsets_and_sideslip_fade():
    f = Fake()
    advance, _ = _stepper(f, trim_norm=(0.1, 0.2, 0.3), offsets=(0.01, 0.02, 0.03), throttle_offset=0.05,
                          beta_fade_k=2.0)
    f.written.clear()
    snap, out, _x, ce, ca, cr = advance((0.0, 0.0), 0.0, 0.0, 0.5)
    assert (ce, ca, cr) == (0.5 * 2.0 - 0.1 + 0.01, -0.25 * 4.0 - 0.2 + 0.02, 0.125 * 8.0 - 0.3 + 0.03)
    assert f.written[3:] == [("t0", 0.75 + 0.05), ("t1", 0.75 + 0.05)]
    seen = f.seen[-1][0]
    assert seen[6] == snap[6] - 0.5 and seen[7] == snap[7] + 0.5 * 2.0      # the law sees the faded sideslip
    assert seen[:6] == snap[:6] and seen[8:] == snap[8:]
    assert snap[6] == f.values["beta_rad"]                                   # the caller the measured one
    advance((0.0, 0.0), 0.0, 0.0, 0.0)
    assert f.seen[-1][0] == f.seen[-1][0][:6] + (f.values["beta_rad"], f.values["beta_dot_rad_s"]) + seen[8:]
