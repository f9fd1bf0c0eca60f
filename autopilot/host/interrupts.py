"""Ctrl-C and SIGTERM during a flight: stop the loop, keep what is flown, never leave a half-written file.

`autopilot fly` runs under :func:`handling`: SIGINT and SIGTERM raise :class:`Interrupted` (a
:class:`KeyboardInterrupt`, so every ``except KeyboardInterrupt`` sees both) in the main thread, which stops the
flight loop. Inside a :func:`critical` section (moving a log chunk) a signal is held until the section ends, then
raised. Once the loop has ended, :func:`hold` holds every signal until the log, ``summary.json`` and
``flight.toml`` are written (:func:`release`, which then raises the first one held: the plots are skipped). That
is the "two Ctrl-C 1.5 s apart" case: the first stops the flight, the second waits for the write. A third signal
while holding abandons the write at once; every file is written under a temporary name and renamed when complete,
so even then no file is left truncated.

Off the main thread (a threaded campaign worker) Python cannot install handlers: :func:`handling` is then a no-op
and :func:`critical` only tracks nesting.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator

SIGNAL_NAMES = {signal.SIGINT: "Ctrl-C", signal.SIGTERM: "SIGTERM"}


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM; ``signum`` says which (exit status ``128 + signum``)."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(SIGNAL_NAMES.get(signum, f"signal {signum}"))
        self.signum = int(signum)

    @property
    def label(self) -> str:
        return SIGNAL_NAMES.get(self.signum, f"signal {self.signum}")


class _State:
    active = 0                  # nesting of handling()
    depth = 0                   # nesting of critical sections
    hold = False                # after a flight: hold every signal until release()
    held: list[int] = []        # signals received while held


_STATE = _State()


def _handler(signum, _frame) -> None:
    if _STATE.depth > 0 or _STATE.hold:
        _STATE.held.append(signum)
        if _STATE.hold and len(_STATE.held) == 1:
            print("\nautopilot: writing the log and summary first (interrupt twice more to abandon them)",
                  file=sys.stderr, flush=True)
        if not (_STATE.hold and len(_STATE.held) >= 3):
            return
    raise Interrupted(signum)


@contextlib.contextmanager
def handling(signals: tuple[int, ...] = (signal.SIGINT, signal.SIGTERM)) -> Iterator[None]:
    """SIGINT/SIGTERM raise :class:`Interrupted` (held inside :func:`critical` and after :func:`hold`) while the
    block runs; nested use is a no-op."""
    if threading.current_thread() is not threading.main_thread() or _STATE.active:
        yield
        return
    previous = {s: signal.getsignal(s) for s in signals}
    for s in signals:
        signal.signal(s, _handler)
    _STATE.active += 1
    try:
        yield
    finally:
        _STATE.active -= 1
        _STATE.hold, _STATE.held, _STATE.depth = False, [], 0
        for s, h in previous.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


@contextlib.contextmanager
def critical() -> Iterator[None]:
    """Hold SIGINT/SIGTERM until the block ends, then raise the first one held (unless :func:`hold` is on)."""
    _STATE.depth += 1
    try:
        yield
    finally:
        _STATE.depth -= 1
        if _STATE.depth == 0 and not _STATE.hold and _STATE.held:
            signum = _STATE.held[0]
            _STATE.held = []
            raise Interrupted(signum)


def hold() -> None:
    """From now on hold every signal (the flight is over; its output is being written) until :func:`release`.
    Only under :func:`handling` (else nothing would release it)."""
    if _STATE.active:
        _STATE.hold = True


def release(raise_held: bool = True) -> None:
    """End :func:`hold`; raise the first signal held meanwhile, if any (``raise_held``; else forget it)."""
    _STATE.hold = False
    if not raise_held:
        _STATE.held = []
    if _STATE.held and _STATE.depth == 0:
        signum = _STATE.held[0]
        _STATE.held = []
        raise Interrupted(signum)
