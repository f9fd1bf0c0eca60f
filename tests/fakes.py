"""Stand-in laws shared by the tests of law wrappers (sensors, delays): the smallest law the host interface takes."""

from __future__ import annotations


class EchoLaw:
    """One state, one output; ``step`` keeps the snapshot it was given (``seen``) and returns its first entry as the
    output, so a wrapper's delay and noise show directly."""

    state_names = ("a",)
    output_names = ("x",)

    def initial_state(self):
        return (0.0,)

    def step(self, s, x, gc, pc):
        self.seen = s
        return (s[0],), (0.0,)
