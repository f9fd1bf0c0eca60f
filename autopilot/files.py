"""The one place input files are opened and output paths are checked.

Every reader of a user's file (flight files, derivative files, campaign files, aircraft configurations) goes
through :func:`read_text_file`, so a path that is a folder, a device, a symlink loop, unreadable, or a file that is
not UTF-8 text (a binary, a Latin-1 file) is one :class:`~autopilot.errors.UserInputError` naming the file and what
it is, whatever the command. :func:`check_output_dir` and :func:`check_output_file` find a bad ``--out`` before
anything is flown. :func:`safe_path_name` turns a free-text name (a flight file's ``name``) into one path component.

This module sits below ``models/`` in the layering: it imports only the standard library and :mod:`autopilot.errors`.
"""

from __future__ import annotations

import errno
import json
import os
import re
import stat
import tempfile
import tomllib
from pathlib import Path
from typing import Any

from autopilot.errors import UserInputError

MAX_INPUT_BYTES: int = 64 * 1024 * 1024
"""Largest input file read (64 MiB): a flight, campaign or derivative file is a few kB; an identification grid of
1000 points with its linearizations is a few MB."""


def _what_is(p: Path) -> str | None:
    """Why ``p`` cannot be read as a regular file, in words (None: it is a regular file)."""
    try:
        st = p.stat()
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            return "is a symlink loop"
        if exc.errno == errno.ENOENT:
            return "is a dangling symlink" if p.is_symlink() else "does not exist"
        if exc.errno == errno.ENOTDIR:
            return "does not exist (a part of its path is a file, not a folder)"
        if exc.errno == errno.EACCES:
            return "cannot be reached (permission denied)"
        return f"cannot be read ({exc.strerror or exc})"
    if stat.S_ISDIR(st.st_mode):
        return "is a folder, not a file"
    if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode):
        return "is a device, not a file"
    if stat.S_ISFIFO(st.st_mode):
        return "is a pipe, not a file"
    if stat.S_ISSOCK(st.st_mode):
        return "is a socket, not a file"
    if not stat.S_ISREG(st.st_mode):
        return "is not a regular file"
    if st.st_size > MAX_INPUT_BYTES:
        return f"is {st.st_size / 2**20:.0f} MiB; allowed: at most {MAX_INPUT_BYTES // 2**20} MiB"
    return None


def path_problem(path: str | Path) -> str | None:
    """Why ``path`` is not a readable regular file, in words ("does not exist", "is a folder, not a file",
    "is a device, not a file", "is a symlink loop", ...), or None when it is one."""
    return _what_is(Path(path))


def read_text_file(path: str | Path, kind: str) -> str:
    """The UTF-8 text of the regular file ``path``.

    Parameters
    ----------
    path : str or Path
        The file.
    kind : str
        What the file is for, in words (``"flight file"``, ``"derivative file"``): the start of every message.

    Raises
    ------
    UserInputError
        One line: ``<kind> '<path>' <what is wrong>`` (does not exist, is a folder, a device, a symlink loop,
        unreadable, not UTF-8 text with the offset of the first bad byte).
    """
    p = Path(path)
    why = _what_is(p)
    if why is not None:
        raise UserInputError(f"{kind} {str(p)!r} {why}")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise UserInputError(f"{kind} {str(p)!r} cannot be read ({exc.strerror or exc})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise UserInputError(f"{kind} {str(p)!r} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset "
                             f"{exc.start}); allowed: a UTF-8 text file (TOML/JSON)") from None
    if "\x00" in text:
        raise UserInputError(f"{kind} {str(p)!r} is not a text file (it holds NUL bytes); allowed: a UTF-8 text "
                             "file (TOML/JSON)")
    return text.removeprefix("\ufeff")


def read_toml_file(path: str | Path, kind: str) -> dict[str, Any]:
    """The table of the TOML file ``path`` (:func:`read_text_file`'s checks, then the TOML syntax)."""
    text = read_text_file(path, kind)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserInputError(f"{kind} {str(path)!r} is not valid TOML ({exc})") from None


def read_data_file(path: str | Path, kind: str) -> dict[str, Any]:
    """A TOML or JSON file (``.json`` is JSON, anything else TOML) as a table; the top level must be a table."""
    p = Path(path)
    text = read_text_file(p, kind)
    if p.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise UserInputError(f"{kind} {str(p)!r} is not valid JSON ({exc})") from None
        if not isinstance(data, dict):
            raise UserInputError(f"{kind} {str(p)!r}: the top level is a {type(data).__name__}; allowed: an "
                                 "object of derivatives")
        return data
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise UserInputError(f"{kind} {str(p)!r} is not valid TOML ({exc})") from None


# ---------------------------------------------------------------- output paths
def _probe_folder(folder: Path, flag: str, target: Path) -> None:
    """``folder`` exists and is a folder: create and remove a file in it (access bits lie for root, /proc, ...)."""
    try:
        fd, name = tempfile.mkstemp(prefix=".autopilot-probe-", dir=folder)
    except OSError as exc:
        raise UserInputError(f"{flag} {str(target)!r}: cannot write in {str(folder)!r} "
                             f"({exc.strerror or exc})") from None
    os.close(fd)
    os.unlink(name)


def _existing_ancestor(p: Path, flag: str, target: Path) -> Path:
    """The nearest existing ancestor of ``p`` (it must be a folder)."""
    q = p.absolute().parent
    while True:
        try:
            st = q.stat()
        except FileNotFoundError:
            q = q.parent
            continue
        except OSError as exc:
            raise UserInputError(f"{flag} {str(target)!r}: {str(q)!r} cannot be used "
                                 f"({exc.strerror or exc})") from None
        if not stat.S_ISDIR(st.st_mode):
            raise UserInputError(f"{flag} {str(target)!r}: {str(q)!r} is a file, not a folder; allowed: a "
                                 "path whose parents are folders")
        return q


def check_output_dir(path: str | Path, flag: str = "--out") -> Path:
    """Check, without creating anything, that ``path`` can be (or is) a writable run folder.

    Raises
    ------
    UserInputError
        ``path`` is a file (or a device, a symlink loop), lies under a file, or cannot be written in.
    """
    p = Path(path)
    if os.path.lexists(p):
        why = _what_is(p)
        if why == "is a folder, not a file":
            _probe_folder(p, flag, p)
            return p
        why = (why or "is a file").replace(", not a file", "")
        raise UserInputError(f"{flag} {str(p)!r} {why}; allowed: a folder (new or existing)")
    _probe_folder(_existing_ancestor(p, flag, p), flag, p)
    return p


def check_output_file(path: str | Path, flag: str = "--out") -> Path:
    """Check, without creating anything, that the file ``path`` can be written (new, or a regular file)."""
    p = Path(path)
    if os.path.lexists(p):
        why = _what_is(p)
        if why is not None and "MiB" not in why:  # a folder, device, loop...: not a file we may replace
            raise UserInputError(f"{flag} {str(p)!r} {why}; allowed: a new or existing regular file")
        _probe_folder(p.absolute().parent, flag, p)
        return p
    _probe_folder(_existing_ancestor(p, flag, p), flag, p)
    return p


_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]+")


def safe_path_name(name: str, default: str = "flight") -> str:
    """``name`` as a single, harmless path component: separators and other characters outside
    ``[A-Za-z0-9._+-]`` become ``_``, leading dots go (no ``..``, no hidden files), at most 80 characters.

    >>> safe_path_name("../../../escape"), safe_path_name("/etc/evil"), safe_path_name("turn 90")
    ('escape', 'etc_evil', 'turn_90')
    """
    s = _UNSAFE.sub("_", name).strip("_")
    s = re.sub(r"_*\.\.+_*", "_", s).strip("._")
    return s[:80] or default
