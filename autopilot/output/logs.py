"""Run-folder files: ``log.csv`` (``time_s`` plus unit-suffixed columns), ``summary.json``, ``config.json``.

:func:`with_degrees` adds a ``*_deg`` (or ``*_deg_s``) column for every ``*_rad`` (``*_rad_s``) column so that the
plots only read columns; the csv keeps both.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from autopilot.conventions import DEG_PER_RAD
from autopilot.errors import UserInputError

LOG_FILE = "log.csv"
SUMMARY_FILE = "summary.json"
CONFIG_FILE = "config.json"


def with_degrees(log: pd.DataFrame) -> pd.DataFrame:
    """A copy with degree columns beside every radian column (``phi_rad`` -> ``phi_deg``, ``q_rad_s`` -> ``q_deg_s``)."""
    out = log.copy()
    for col in log.columns:
        for suffix, new in (("_rad", "_deg"), ("_rad_s", "_deg_s")):
            if col.endswith(suffix):
                out[col[: -len(suffix)] + new] = log[col] * DEG_PER_RAD
    return out


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, complex):
        return [x.real, x.imag]
    return x


def make_run_dir(path: str | Path) -> Path:
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise UserInputError(f"output folder {str(out)!r} exists and is not a folder")
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_log(log: pd.DataFrame, folder: str | Path) -> Path:
    """Write ``log.csv`` (degree columns added) into ``folder``."""
    if "time_s" not in log.columns:
        raise UserInputError("a log needs a time_s column")
    path = Path(folder) / LOG_FILE
    with_degrees(log).to_csv(path, index=False, float_format="%.10g")
    return path


def read_log(folder_or_file: str | Path) -> pd.DataFrame:
    p = Path(folder_or_file)
    p = p / LOG_FILE if p.is_dir() else p
    if not p.is_file():
        raise UserInputError(f"log file {str(p)!r} does not exist")
    return pd.read_csv(p)


def write_json(data: dict, folder: str | Path, name: str) -> Path:
    path = Path(folder) / name
    path.write_text(json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")
    return path
