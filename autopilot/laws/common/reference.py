"""The Eq. 31 reference model every decoupling law follows (a smooth command prefilter, one per channel).

``y_ref''' + c y_ref'' + b y_ref' + a (y_ref - y_c) = 0``: the response the paper's closed loop has (Eq. 31) and
the one the laws' error dynamics are measured against. The laws integrate ``(y_ref, y_ref', y_ref'')`` as
controller state; :func:`reference_jerk` is its third derivative.
"""

from __future__ import annotations


def reference_jerk(a: float, b: float, c: float, rate: float, acc: float, offset: float) -> float:
    """``y_ref'''`` of Eq. 31 (rad/s^3) from ``y_ref'`` (rad/s), ``y_ref''`` (rad/s^2) and the offset from the
    command ``y_ref - y_c`` (rad; for a heading, wrapped to +-pi by the caller)."""
    return -c * acc - b * rate - a * offset
