"""Flight-log recorder: rows in typed float64 chunks (columns named once), optionally streamed to disk as they fill.

The per-step loop appends one tuple per column group (e.g. snapshot, law outputs, controller state, the rest) to
plain lists (an append is ~0.08 us; a numpy row assignment is ~1 us); every ``chunk_rows`` rows :meth:`flush`
moves them into a preallocated float64 array and empties the lists, so a flight never holds more than one chunk of
Python tuples (a one-hour flight at 120 Hz would hold ~1.4 GB of them). Where the chunk goes:

* in memory (``spill=None``): into one preallocated column-major array of ``max_rows`` rows (``np.empty``: the
  pages of rows never flown are never touched), read as a DataFrame without a copy at the end;
* streamed (``spill=PATH``): the whole chunk is appended to ``PATH`` as raw float64 rows (``ndarray.tofile``; a
  killed process leaves every complete chunk readable), and only the ``keep`` columns (those the summary needs)
  stay in memory. :meth:`RecordedLog.chunks` reads the file back chunk by chunk, so writing the final log file
  never holds the whole log.

``derive(columns, row0) -> {name: array}`` adds the columns computed from others per chunk (e.g. ``time_s``).
Nothing here knows about aircraft or laws: plotting and output code compute nothing, the host names the columns.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator, Sequence
from itertools import chain
from pathlib import Path

import numpy as np
import pandas as pd

DEFAULT_CHUNK_ROWS = 8192
"""Rows per chunk: 8192 rows of 60 columns is 3.9 MB of float64 and ~20 MB of tuples before a flush."""


class LogRecorder:
    """Collects rows of float columns in chunks; see the module docstring.

    Parameters
    ----------
    groups : sequence of tuple of str
        Column names of each appended tuple, in append order (the loop calls ``appends[i](tuple)`` per group).
    derived : tuple of str
        Columns that ``derive`` computes per chunk.
    derive : callable, optional
        ``derive(cols, row0) -> dict``: ``cols`` maps every group column to its chunk array, ``row0`` is the index
        of the chunk's first row.
    order : tuple of str, optional
        Column order of the log (default: derived, then the groups').
    max_rows : int
        Upper bound on rows (the flight's frames); memory is reserved lazily.
    chunk_rows : int
        Rows per chunk.
    spill : path, optional
        Stream every chunk to this file (raw float64 rows, ``len(order)`` columns).
    keep : iterable of str, optional
        With ``spill``: the columns kept in memory (default all).
    """

    def __init__(self, groups: Sequence[tuple[str, ...]], *, derived: tuple[str, ...] = (),
                 derive: Callable[[dict, int], dict] | None = None, order: Sequence[str] | None = None,
                 max_rows: int, chunk_rows: int = DEFAULT_CHUNK_ROWS, spill: str | Path | None = None,
                 keep: Sequence[str] | None = None) -> None:
        self.groups = tuple(tuple(g) for g in groups)
        self.derived = tuple(derived)
        self._derive = derive
        group_cols = tuple(c for g in self.groups for c in g)
        self.columns = tuple(order) if order is not None else tuple(
            c for c in self.derived + group_cols if not c.startswith("_"))
        internal = tuple(c for c in self.derived + group_cols if c not in set(self.columns))
        if (sorted(self.columns + internal) != sorted(self.derived + group_cols)
                or not all(c.startswith("_") for c in internal)):
            raise ValueError("order must name every group and derived column once (internal ones start with _)")
        self.index = {c: i for i, c in enumerate(self.columns + internal)}
        self._width = len(self.columns) + len(internal)
        self.chunk_rows = max(1, int(chunk_rows))
        self.max_rows = max(1, int(max_rows))
        self.lists: tuple[list, ...] = tuple([] for _ in self.groups)
        self.appends = tuple(lst.append for lst in self.lists)
        self.rows = 0
        self.spill = Path(spill) if spill is not None else None
        self.keep = tuple(self.columns if keep is None or self.spill is None else
                          [c for c in self.columns if c in set(keep)])
        self._keep_idx = np.array([self.index[c] for c in self.keep], dtype=np.intp)
        # column-major: each kept column is one contiguous run of max_rows floats
        self._kept = np.empty((self.max_rows, len(self.keep)), dtype=np.float64, order="F")
        self._chunk = np.empty((self.chunk_rows, self._width), dtype=np.float64) if self.spill else None
        self._fh = open(self.spill, "wb") if self.spill is not None else None
        self._slices = [[self.index[c] for c in g] for g in self.groups]

    # ---------------------------------------------------------------------------------------------- filling
    def flush(self) -> int:
        """Move the buffered rows into the typed store (and to disk); returns the number of rows moved.

        The last group is appended last in a step: an interrupt inside a step leaves the earlier groups one row
        longer, so the row count is that of the last group.
        """
        n = len(self.lists[-1])
        if n == 0:
            for lst in self.lists:
                lst.clear()
            return 0
        n = min(n, self.max_rows - self.rows)
        block = self._chunk[:n] if self._chunk is not None else np.empty((n, self._width))
        cols: dict[str, np.ndarray] = {}
        for names, idx, lst in zip(self.groups, self._slices, self.lists):
            w = len(names)
            arr = np.fromiter(chain.from_iterable(lst[:n]), np.float64, n * w).reshape(n, w)
            block[:, idx] = arr          # (a fancy-index store: one pass over the chunk per group)
            lst.clear()
        if self.derived:
            for c, j in self.index.items():
                if c not in self.derived:
                    cols[c] = block[:, j]
            extra = self._derive(cols, self.rows)
            for c in self.derived:
                block[:, self.index[c]] = extra[c]
        if self._fh is not None:
            np.ascontiguousarray(block[:, :len(self.columns)]).tofile(self._fh)
        self._kept[self.rows:self.rows + n] = block[:, self._keep_idx]
        self.rows += n
        return n

    def finish(self) -> RecordedLog:
        """Flush the last rows, close the stream; the recorded log."""
        self.flush()
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        frame = pd.DataFrame(self._kept[:self.rows], columns=list(self.keep), copy=False)
        return RecordedLog(self.columns, frame, self.rows, self.spill)

    def close(self) -> None:
        """Close the stream without flushing (an error path)."""
        if self._fh is not None:
            self._fh.close()
            self._fh = None


class RecordedLog:
    """A finished recording: the in-memory columns (``frame``) and, when streamed, the file of every column.

    ``frame`` may gain columns computed after the flight (references, deviations); :meth:`chunks` yields the whole
    log, chunk by chunk, with those columns too, in :attr:`columns` order followed by the added ones.
    """

    def __init__(self, columns: tuple[str, ...], frame: pd.DataFrame, rows: int, spill: Path | None) -> None:
        self.recorded_columns = columns
        self.frame = frame
        self.rows = rows
        self.spill = spill
        self.file: Path | None = None      # the written log file, once there is one (the spill is then removed)
        self.reader: Callable[[Path], pd.DataFrame] | None = None

    @property
    def complete(self) -> bool:
        """Whether :attr:`frame` holds every column (no need to read anything back)."""
        return set(self.recorded_columns) <= set(self.frame.columns)

    def column_order(self) -> list[str]:
        added = [c for c in self.frame.columns if c not in set(self.recorded_columns)]
        return list(self.recorded_columns) + added

    def chunks(self, rows: int = 65536) -> Iterator[pd.DataFrame]:
        """The whole log as DataFrames of at most ``rows`` rows (index continuing across chunks)."""
        order = self.column_order()
        if self.complete:
            for r0 in range(0, self.rows, rows) or [0]:
                yield self.frame.iloc[r0:r0 + rows][order]
            return
        if self.spill is None or not self.spill.is_file():
            raise FileNotFoundError(f"the streamed log {self.spill} is gone")
        ncol = len(self.recorded_columns)
        data = np.memmap(self.spill, dtype=np.float64, mode="r", shape=(self.rows, ncol)) if self.rows else \
            np.empty((0, ncol))
        extra = [c for c in order if c not in set(self.recorded_columns)]
        for r0 in range(0, self.rows, rows) or [0]:
            block = np.array(data[r0:r0 + rows])
            df = pd.DataFrame(block, columns=list(self.recorded_columns), index=range(r0, r0 + len(block)))
            for c in extra:
                df[c] = self.frame[c].to_numpy()[r0:r0 + len(block)]
            for c in self.frame.columns:  # a kept column may have been retyped after the flight (int flags)
                if c in df.columns and self.frame[c].dtype != df[c].dtype:
                    df[c] = df[c].astype(self.frame[c].dtype)
            yield df[order]
        del data

    def dataframe(self) -> pd.DataFrame:
        """The whole log in memory (read back from the written file or the stream when not kept)."""
        if self.complete:
            return self.frame[self.column_order()]
        if self.file is not None and self.reader is not None and self.file.is_file():
            return self.reader(self.file)
        return pd.concat(list(self.chunks()))

    def discard_spill(self) -> None:
        if self.spill is not None:
            try:
                os.unlink(self.spill)
            except FileNotFoundError:
                pass
