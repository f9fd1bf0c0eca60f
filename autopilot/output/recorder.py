"""Flight-log recorder: rows in typed float64 chunks (columns named once), optionally streamed to disk as they fill.

Two ways to fill it. The flight loop packs each row straight into a preallocated float64 chunk buffer
(:meth:`LogRecorder.packer`: one ``struct.pack_into`` call per row, every group's columns in order, about 1 us for
50 columns against 1.7 us for appending the row's tuples and converting them in batches); other callers append one
tuple per column group (e.g. snapshot, law outputs, controller state, the rest) to plain lists, and every
``batch_rows`` rows :meth:`flush` moves them into the chunk buffer and empties the lists, so a flight never holds
more than a few hundred rows of Python tuples (a one-hour flight at 120 Hz would hold ~1.4 GB of them). A full
chunk buffer (``chunk_rows``) is committed:

* in memory (``spill=None``): into one preallocated column-major array of ``max_rows`` rows (``np.empty``: the
  pages of rows never flown are never touched), read as a DataFrame without a copy at the end;
* streamed (``spill=PATH``): every full chunk is appended to ``PATH`` as raw float64 rows (``ndarray.tofile``; a
  killed process leaves every complete chunk readable), the last partial chunk stays in memory (a flight shorter
  than a chunk writes no stream), and only the ``keep`` columns (those the summary needs) are kept for the whole
  flight. :meth:`RecordedLog.column_chunks` reads the stream back chunk by chunk, so writing the final log file
  never holds the whole log.

``derive(columns, row0) -> {name: array}`` adds the columns computed from others per chunk (e.g. ``time_s``).
Nothing here knows about aircraft or laws: plotting and output code compute nothing, the host names the columns.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable, Iterator, Sequence
from itertools import chain
from pathlib import Path
from time import process_time

import numpy as np
import pandas as pd

DEFAULT_CHUNK_ROWS = 8192
"""Rows per chunk (streamed, and handed to the log writer, as one block): 8192 rows of 60 columns is 3.9 MB."""
DEFAULT_BATCH_ROWS = 256
"""Rows of tuples held before they move into the chunk buffer (~0.4 MB of tuples)."""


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
    batch_rows : int
        Rows of tuples the loop buffers before calling :meth:`flush` (it checks ``len(lists[-1])`` or counts).
    spill : path, optional
        Stream every chunk to this file (raw float64 rows, ``len(order)`` columns).
    keep : iterable of str, optional
        With ``spill``: the columns kept in memory (default all).
    """

    def __init__(self, groups: Sequence[tuple[str, ...]], *, derived: tuple[str, ...] = (),
                 derive: Callable[[dict, int], dict] | None = None, order: Sequence[str] | None = None,
                 max_rows: int, chunk_rows: int = DEFAULT_CHUNK_ROWS, batch_rows: int = DEFAULT_BATCH_ROWS,
                 spill: str | Path | None = None, keep: Sequence[str] | None = None) -> None:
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
        # the chunk buffer holds the groups side by side (a batch is one slice store per group), then the derived
        layout = group_cols + self.derived
        self._col = {c: i for i, c in enumerate(layout)}
        self._spans = []
        i = 0
        for g in self.groups:
            self._spans.append((i, i + len(g), len(g)))
            i += len(g)
        self._order_idx = np.array([self._col[c] for c in self.columns], dtype=np.intp)
        self.chunk_rows = max(1, int(chunk_rows))
        self.batch_rows = max(1, min(int(batch_rows), self.chunk_rows))
        self.max_rows = max(1, int(max_rows))
        self.lists: tuple[list, ...] = tuple([] for _ in self.groups)
        self.appends = tuple(lst.append for lst in self.lists)
        self.rows = 0            # rows committed (derived, streamed, kept)
        self._fill = 0           # rows in the chunk buffer, not yet committed
        self.spill = Path(spill) if spill is not None else None
        self.keep = tuple(self.columns if keep is None or self.spill is None else
                          [c for c in self.columns if c in set(keep)])
        self._keep_idx = np.array([self._col[c] for c in self.keep], dtype=np.intp)
        # column-major: each kept column is one contiguous run of max_rows floats (pages touched as rows come)
        self._kept = np.empty((self.max_rows, len(self.keep)), dtype=np.float64, order="F")
        self._chunk = np.empty((self.chunk_rows, len(layout)), dtype=np.float64)
        self._fh = open(self.spill, "wb") if self.spill is not None else None
        self._streamed = 0       # rows written to the stream
        self.cpu_s = 0.0         # CPU time spent in flush (moving rows, committing chunks)
        self._tail: np.ndarray | None = None

    # ---------------------------------------------------------------------------------------------- filling
    def packer(self) -> tuple[Callable[..., None], memoryview, int]:
        """``(pack, buffer, row_bytes)`` for filling rows in place: ``pack(buffer, offset, *row)`` writes one row
        (the groups' columns in order; bools and ints as floats) at byte ``offset`` of the chunk buffer; the caller
        advances ``offset`` by ``row_bytes`` and calls :meth:`filled` with the rows written when ``offset`` reaches
        ``len(buffer)`` (a full chunk) and before :meth:`finish`. One C call per row: an interrupt between rows
        leaves whole rows only."""
        width = sum(w for _a, _b, w in self._spans)
        return struct.Struct(f"={width}d").pack_into, memoryview(self._chunk).cast("B"), self._chunk.shape[1] * 8

    def filled(self, rows: int) -> None:
        """``rows`` rows were packed into the chunk buffer (from its start) since the last call: commit them when
        they fill it."""
        t0 = process_time()
        self._fill = min(int(rows), self.max_rows - self.rows)
        if self._fill == self.chunk_rows:
            self._commit()
        self.cpu_s += process_time() - t0

    def flush(self) -> int:
        """Move the buffered rows into the chunk buffer (committing it when full); returns the rows moved.

        The loop calls it every :attr:`batch_rows` rows: converting a few hundred rows while their tuples are
        still in the CPU cache, and freeing them there, costs a third of doing it for a whole flight at the end
        (measured: 1.5 against 4.5 us per row). The last group is appended last in a step: an interrupt inside a
        step leaves the earlier groups one row longer, so the row count is that of the last group.
        """
        t0 = process_time()
        n = len(self.lists[-1])
        moved = 0
        while n > 0:
            m = min(n, self.chunk_rows - self._fill, self.max_rows - self.rows - self._fill)
            if m <= 0:
                break
            f = self._fill
            for (a, b, w), lst in zip(self._spans, self.lists):
                self._chunk[f:f + m, a:b] = np.fromiter(chain.from_iterable(lst[:m]), np.float64,
                                                        m * w).reshape(m, w)
                del lst[:m]
            self._fill += m
            moved += m
            n -= m
            if self._fill == self.chunk_rows:
                self._commit()
        for lst in self.lists:
            lst.clear()
        self.cpu_s += process_time() - t0
        return moved

    def _commit(self, last: bool = False) -> None:
        """The chunk buffer is complete: derived columns, then to the stream and the kept columns. The ``last``
        (partial) chunk of a streamed flight stays in memory as the log's tail (a flight shorter than a chunk
        writes no stream at all)."""
        n = self._fill
        if n == 0:
            return
        block = self._chunk[:n]
        if self.derived:
            cols = {c: block[:, j] for c, j in self._col.items() if c not in self.derived}
            extra = self._derive(cols, self.rows)
            for c in self.derived:
                block[:, self._col[c]] = extra[c]
        if self._fh is not None:
            if last:
                self._tail = block[:, self._order_idx]
            else:
                block[:, self._order_idx].tofile(self._fh)
                self._streamed += n
        self._kept[self.rows:self.rows + n] = block[:, self._keep_idx]
        self.rows += n
        self._fill = 0

    def finish(self) -> RecordedLog:
        """Flush and commit the last rows, close the stream; the recorded log."""
        self.flush()
        self._commit(last=True)
        if self._fh is not None:
            self._fh.close()
            self._fh = None
        frame = pd.DataFrame(self._kept[:self.rows], columns=list(self.keep), copy=False)
        return RecordedLog(self.columns, frame, self.rows, self.spill, self._streamed, self._tail)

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

    def __init__(self, columns: tuple[str, ...], frame: pd.DataFrame, rows: int, spill: Path | None,
                 streamed: int = 0, tail: np.ndarray | None = None) -> None:
        self.recorded_columns = columns
        self.frame = frame
        self.rows = rows
        self.spill = spill
        self.streamed = streamed          # rows 0..streamed-1 are in the spill file
        self.tail = tail                  # the rows after them (every recorded column), in memory
        self.file: Path | None = None      # the written log file, once there is one (the spill is then removed)
        self.reader: Callable[[Path, list[str]], pd.DataFrame] | None = None
        self._full: pd.DataFrame | None = None

    @property
    def complete(self) -> bool:
        """Whether :attr:`frame` holds every column (no need to read anything back)."""
        return set(self.recorded_columns) <= set(self.frame.columns)

    def column_order(self) -> list[str]:
        added = [c for c in self.frame.columns if c not in set(self.recorded_columns)]
        return list(self.recorded_columns) + added

    def column_chunks(self, rows: int = 65536) -> Iterator[dict[str, np.ndarray]]:
        """The whole log as ``{column: array}`` blocks of at most ``rows`` rows, in :meth:`column_order`."""
        order = self.column_order()
        if self.complete:
            cols = {c: self.frame[c].to_numpy() for c in order}
            for r0 in range(0, self.rows, rows) or [0]:
                yield {c: v[r0:r0 + rows] for c, v in cols.items()}
            return
        ncol = len(self.recorded_columns)
        if self.streamed and (self.spill is None or not self.spill.is_file()):
            raise FileNotFoundError(f"the streamed log {self.spill} is gone")
        # read, not memory-mapped: mapped pages of the file would count in the process's memory as they are read
        fh = open(self.spill, "rb") if self.streamed else None
        tail = self.tail if self.tail is not None else np.empty((0, ncol))
        kept = {c: self.frame[c].to_numpy() for c in self.frame.columns}
        index = {c: j for j, c in enumerate(self.recorded_columns)}
        for r0 in range(0, self.rows, rows) or [0]:
            r1 = min(self.rows, r0 + rows)
            parts = []
            if r0 < self.streamed:
                m = min(r1, self.streamed) - r0
                fh.seek(r0 * ncol * 8)
                parts.append(np.fromfile(fh, dtype=np.float64, count=m * ncol).reshape(m, ncol))
            if r1 > self.streamed:
                parts.append(tail[max(0, r0 - self.streamed):r1 - self.streamed])
            block = (parts[0] if len(parts) == 1 else np.concatenate(parts) if parts else tail[:0]).T
            n = block.shape[1]
            # a kept column (possibly retyped after the flight: int flags) or one added after it, else the file's
            yield {c: kept[c][r0:r0 + n] if c in kept else np.ascontiguousarray(block[index[c]]) for c in order}
        if fh is not None:
            fh.close()

    def chunks(self, rows: int = 65536) -> Iterator[pd.DataFrame]:
        """The whole log as DataFrames of at most ``rows`` rows (index continuing across chunks)."""
        r0 = 0
        for cols in self.column_chunks(rows):
            n = len(next(iter(cols.values())))
            yield pd.DataFrame(cols, index=range(r0, r0 + n))
            r0 += n

    def dataframe(self) -> pd.DataFrame:
        """The whole log in memory: :attr:`frame` when it holds every column, else read back (from the written log
        file, or the stream) on the first call and kept."""
        if self.complete:
            return self.frame[self.column_order()] if list(self.frame.columns) != self.column_order() else self.frame
        if self._full is None:
            if self.file is not None and self.reader is not None and self.file.is_file():
                self._full = self.reader(self.file, self.column_order())  # without the degree columns
            else:
                self._full = pd.concat(list(self.chunks()))
        return self._full

    def discard_spill(self) -> None:
        if self.spill is not None:
            try:
                os.unlink(self.spill)
            except FileNotFoundError:
                pass
