"""Run-folder files: the log (``log.parquet``, or ``log.csv`` on request: ``time_s`` plus unit-suffixed columns),
``summary.json``, ``config.json``; every file written under a temporary name and renamed when complete.

:func:`with_degrees` adds a ``*_deg`` (or ``*_deg_s``) column for every ``*_rad`` (``*_rad_s``) column so that the
plots only read columns; the log file keeps both. Read a log with ``pd.read_parquet(run / "log.parquet")`` (or
:func:`read_log`, which also reads the CSV form).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from autopilot.conventions import DEG_PER_RAD
from autopilot.errors import UserInputError

LOG_FILES = {"parquet": "log.parquet", "csv": "log.csv"}
"""The run-folder log by format (``[output] log_format``; Parquet by default, see the README for the measurement)."""
LOG_FILE = LOG_FILES["parquet"]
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


def _tmp_name(path: Path) -> Path:
    """A temporary name beside ``path`` (same folder, so the final rename is atomic)."""
    return path.with_name(f".{path.name}.{os.getpid()}.partial")


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Write to a temporary name beside ``path``; rename it to ``path`` when the block ends without an exception
    (an interrupted write leaves the earlier file, or none, never a truncated one)."""
    path = Path(path)
    tmp = _tmp_name(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _degree_columns(columns: Iterable[str]) -> list[tuple[str, str]]:
    """(radian column, degree column) pairs, as :func:`with_degrees` names them."""
    out = []
    for col in columns:
        for suffix, new in (("_rad", "_deg"), ("_rad_s", "_deg_s")):
            if col.endswith(suffix):
                out.append((col, col[: -len(suffix)] + new))
    return out


PARQUET_OPTIONS = {"compression": "lz4", "use_dictionary": False}
"""Parquet writer settings, chosen by measurement (``benchmarks/bench_log.py``, f16 turn90, 6001 rows x 101
columns): float columns byte-stream-split then lz4, no dictionary (flight data has no repeated values): 1/4 of
the default's write time, 60 % of its size."""


def write_log_chunks(chunks: Iterable[pd.DataFrame | Mapping[str, np.ndarray]], folder: str | Path,
                     fmt: str = "parquet", degrees: bool = True, stem: str = "log") -> Path:
    """Write a log given chunk by chunk (DataFrames or ``{column: array}``, same columns in each) into ``folder``
    as ``<stem>.<fmt>`` (default ``LOG_FILES[fmt]``), atomically.

    Parquet: one row group per chunk, float64 columns as flown, int flags as int64 (:data:`PARQUET_OPTIONS`).
    CSV: a header, then every chunk (``%.10g``, the layout of earlier versions). ``degrees`` adds a ``*_deg``
    column beside every ``*_rad`` one (as :func:`with_degrees`). Only one chunk is in memory at a time.
    """
    if fmt not in LOG_FILES:
        raise UserInputError(f"log format {fmt!r}; allowed: {', '.join(LOG_FILES)}")
    path = Path(folder) / f"{stem}.{fmt}"
    with atomic_path(path) as tmp:
        if fmt == "parquet":
            import pyarrow as pa
            import pyarrow.parquet as pq

            writer = None
            try:
                for df in chunks:
                    names = list(df.columns) if isinstance(df, pd.DataFrame) else list(df)
                    if "time_s" not in names:
                        raise UserInputError("a log needs a time_s column")
                    cols = {c: np.asarray(df[c]) for c in names}
                    if degrees:
                        for rad, deg in _degree_columns(names):
                            cols[deg] = cols[rad] * DEG_PER_RAD
                    table = pa.table({c: pa.array(v) for c, v in cols.items()})
                    if writer is None:
                        floats = [c for c, v in cols.items() if v.dtype.kind == "f"]
                        writer = pq.ParquetWriter(tmp, table.schema, use_byte_stream_split=floats,
                                                  **PARQUET_OPTIONS)
                    writer.write_table(table)
            finally:
                if writer is not None:
                    writer.close()
            if writer is None:
                raise UserInputError("a log needs a time_s column")
        else:
            with open(tmp, "w", newline="") as fh:
                first = True
                for df in chunks:
                    df = df if isinstance(df, pd.DataFrame) else pd.DataFrame(df)
                    if "time_s" not in df.columns:
                        raise UserInputError("a log needs a time_s column")
                    if degrees:
                        df = df.assign(**{deg: df[rad].to_numpy() * DEG_PER_RAD
                                          for rad, deg in _degree_columns(df.columns)})
                    df.to_csv(fh, index=False, header=first, float_format="%.10g")
                    first = False
    return path


def write_log(log: pd.DataFrame, folder: str | Path, fmt: str = "parquet", degrees: bool = True,
              stem: str = "log") -> Path:
    """Write ``log`` (degree columns added unless ``degrees`` is false) into ``folder`` as ``<stem>.<fmt>``
    (default ``LOG_FILES[fmt]``), atomically."""
    if "time_s" not in log.columns:
        raise UserInputError("a log needs a time_s column")
    return write_log_chunks([log], folder, fmt, degrees, stem)


def find_log(folder_or_file: str | Path) -> Path:
    """The log file of a run folder (``log.parquet``, else ``log.csv``), or the file itself."""
    p = Path(folder_or_file)
    if p.is_dir():
        for name in LOG_FILES.values():
            if (p / name).is_file():
                return p / name
        raise UserInputError(f"run folder {str(p)!r} has no {' or '.join(LOG_FILES.values())}")
    if not p.is_file():
        raise UserInputError(f"log file {str(p)!r} does not exist")
    return p


def read_log(folder_or_file: str | Path, columns: Sequence[str] | None = None) -> pd.DataFrame:
    """A run's log as a DataFrame: ``pd.read_parquet(run / "log.parquet")`` (or ``pd.read_csv(run / "log.csv")``),
    optionally only ``columns``."""
    p = find_log(folder_or_file)
    cols = list(columns) if columns is not None else None
    if p.suffix == ".parquet":
        return pd.read_parquet(p, columns=cols)
    return pd.read_csv(p, usecols=cols)


def iter_log(folder_or_file: str | Path, columns: Sequence[str] | None = None,
             rows: int = 65536) -> Iterator[pd.DataFrame]:
    """A run's log in blocks of ``rows`` rows (the last may be shorter): a long log never whole in memory."""
    p = find_log(folder_or_file)
    cols = list(columns) if columns is not None else None
    if p.suffix == ".parquet":
        import pyarrow.parquet as pq

        for batch in pq.ParquetFile(p).iter_batches(batch_size=rows, columns=cols):
            yield batch.to_pandas()
    else:
        yield from pd.read_csv(p, usecols=cols, chunksize=rows)


def write_json(data: dict, folder: str | Path, name: str) -> Path:
    """``folder/name`` as JSON, atomically."""
    path = Path(folder) / name
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(_jsonable(data), indent=2, sort_keys=False) + "\n")
    return path


def write_text(path: str | Path, text: str) -> Path:
    """``path`` with ``text``, atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
    return Path(path)
