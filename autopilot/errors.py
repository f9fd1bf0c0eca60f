"""Exception types. A :class:`UserInputError` is what the CLI turns into a one-line message and exit code 2."""

from __future__ import annotations


class AutopilotError(Exception):
    """Base class of every error this package raises on purpose."""


class UserInputError(AutopilotError, ValueError):
    """Bad input from a user (a flag, a flight file, a derivative file): one line, names the value and what is allowed."""


class NotDecouplableError(AutopilotError):
    """D(x) of Theorem 1 is singular everywhere for the chosen outputs and inputs."""


class TrimError(UserInputError):
    """JSBSim could not trim at the requested condition."""


class FlightStopped(AutopilotError):
    """A flight ended early (divergence, singularity, ground contact); carries the reason."""

    def __init__(self, reason: str):
        super().__init__(reason)
        self.reason = reason
