"""A disk cache for functions the theory engine compiles (sympy ``lambdify`` source), so that a new process does not
derive them again.

Deriving a law (Theorem 1's analysis, the Eq. 14 expression, ``lambdify`` with common subexpressions) takes about a
second; the generated Python source is a few lines. :func:`compiled` stores that source under a key made of what
the function depends on (the caller's key, sympy's version and the source of the package's ``theory``, ``models``
and ``laws`` modules, so any change to an equation makes a new entry) and, next time, executes the stored source
instead of deriving it. The cache folder is ``$ASSEO_AUTOPILOT_CACHE``, else ``$XDG_CACHE_HOME/asseo-autopilot``,
else ``~/.cache/asseo-autopilot``; an unwritable folder only means no caching.

**Bounded** (:func:`prune`, least recently used first): a hit refreshes the entry's mtime, and a store removes the
entries beyond :data:`MAX_ENTRIES`, the oldest mtime first (on the first store of a process, then every
:data:`PRUNE_EVERY`-th). Every change to an equation's sources, and every new key (the zero dynamics of each
derivative set a campaign draws), makes a new entry; nothing ever removed them before (14 000 entries, 60 MB, on
the development machine after three sessions). The C extensions of :mod:`autopilot.theory.compiled` (``c/``) are
bounded the same way by their own cap. Interrupted writes (``*.tmp``, ``.build-*``) older than
:data:`STALE_S` go too.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import json
import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

_PACKAGE = Path(__file__).resolve().parents[1]

MAX_ENTRIES = 5000
"""Entries the code cache keeps (a few KB each: about 20 MB); beyond it the least recently used go."""

PRUNE_EVERY = 256
"""A process prunes on its first store and then every this many stores (a prune lists the folder: ~10 ms)."""

STALE_S = 3600.0
"""Age (s) beyond which a temporary file or build folder of an interrupted write is removed."""

_stores = 0


def cache_dir() -> Path:
    env = os.environ.get("ASSEO_AUTOPILOT_CACHE")
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "asseo-autopilot" / "compiled"


@functools.lru_cache(maxsize=1)
def _sources_digest() -> str:
    from importlib.metadata import version

    h = hashlib.sha256(version("sympy").encode())  # the installed version, without importing sympy (0.3-0.5 s)
    for sub in ("theory", "models", "laws"):
        for f in sorted((_PACKAGE / sub).rglob("*.py")):
            h.update(f.relative_to(_PACKAGE).as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()


def _entry(name: str, key: Any, suffix: str) -> Path:
    digest = hashlib.sha256(f"{name}\n{key!r}\n{_sources_digest()}".encode()).hexdigest()[:24]
    return cache_dir() / f"{name}-{digest}{suffix}"


def touch(path: Path) -> None:
    """Mark a cache entry as used now (its mtime: what :func:`prune` orders by); a read-only cache is left as is."""
    try:
        os.utime(path)
    except OSError:
        pass


def prune(folder: Path, max_entries: int, entry_of: Callable[[str], str] | None = None) -> int:
    """Remove the least recently used entries of ``folder`` beyond ``max_entries``; returns how many went.

    An entry is the set of files whose names ``entry_of`` maps to the same key (default: each file its own entry;
    a C extension and its kept ``.c`` source are one), used at the newest mtime of its files. Subfolders are left
    alone, except a ``.build-*`` folder or a ``*.tmp`` file older than :data:`STALE_S` (an interrupted write).
    Concurrent processes may prune the same folder: a file already gone is skipped; a process that loses an entry
    it was about to read builds it again."""
    try:
        listing = list(os.scandir(folder))
    except OSError:
        return 0
    now = time.time()
    groups: dict[str, list] = {}
    for e in listing:
        try:
            st = e.stat(follow_symlinks=False)
            is_dir = e.is_dir(follow_symlinks=False)
        except OSError:
            continue
        if e.name.startswith(".build-") or e.name.endswith(".tmp"):
            if now - st.st_mtime > STALE_S:
                try:
                    shutil.rmtree(e.path) if is_dir else os.unlink(e.path)
                except OSError:
                    pass
            continue
        if is_dir or e.name.startswith("."):
            continue
        g = groups.setdefault(entry_of(e.name) if entry_of else e.name, [0.0, []])
        g[0] = max(g[0], st.st_mtime)
        g[1].append(e.path)
    n_old = len(groups) - max(0, int(max_entries))
    if n_old <= 0:
        return 0
    for _, paths in sorted(groups.values(), key=lambda g: g[0])[:n_old]:
        for path in paths:
            try:
                os.unlink(path)
            except OSError:
                pass
    return n_old


def _store(path: Path, text: str) -> None:
    global _stores
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False, suffix=".tmp") as tmp:
            tmp.write(text)
        os.replace(tmp.name, path)
    except OSError:
        return
    _stores += 1
    if _stores == 1 or _stores % PRUNE_EVERY == 0:
        prune(path.parent, MAX_ENTRIES)


def stored(name: str, key: Any, build: Callable[[], Any]) -> Any:
    """The JSON value (numbers, strings, lists, dicts) ``build()`` returns, from the disk cache when an entry for
    ``(name, key)`` and the current sources exists (the same key rule as :func:`compiled`); ``build`` is called
    only on a miss. For numeric results of a symbolic analysis (e.g. the zero dynamics at a trim point), so that
    a process which finds them cached needs no sympy."""
    path = _entry(name, key, ".json")
    try:
        value = json.loads(path.read_text())
    except (OSError, ValueError):
        pass
    else:
        touch(path)
        return value
    value = build()
    _store(path, json.dumps(value))
    return value


def compiled(name: str, key: Any, build: Callable[[], Callable]) -> Callable:
    """The function ``build()`` returns (a ``lambdify`` result on the ``math`` module), from the disk cache when an
    entry for ``(name, key)`` and the current sources exists; ``build`` is called only on a miss."""
    path = _entry(name, key, ".py")
    try:
        source = path.read_text()
    except OSError:
        source = None
    if source is not None:
        namespace: dict[str, Any] = {k: getattr(math, k) for k in dir(math) if not k.startswith("_")}
        try:
            exec(compile(source, str(path), "exec"), namespace)  # noqa: S102 - our own generated source
            fn = namespace["_lambdifygenerated"]
            fn.__lambdified_source__ = source  # for :func:`autopilot.theory.specialize.bind_leading`
            touch(path)
            return fn
        except Exception:  # noqa: BLE001 - a damaged entry: derive again
            pass
    fn = build()
    try:
        src = inspect.getsource(fn)
    except OSError:
        return fn
    _store(path, src)
    fn.__lambdified_source__ = src
    return fn
