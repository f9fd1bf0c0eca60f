"""A disk cache for functions the theory engine compiles (sympy ``lambdify`` source), so that a new process does not
derive them again.

Deriving a law (Theorem 1's analysis, the Eq. 14 expression, ``lambdify`` with common subexpressions) takes about a
second; the generated Python source is a few lines. :func:`compiled` stores that source under a key made of what
the function depends on (the caller's key, sympy's version and the source of the package's ``theory``, ``models``
and ``laws`` modules, so any change to an equation makes a new entry) and, next time, executes the stored source
instead of deriving it. The cache folder is ``$ASSEO_AUTOPILOT_CACHE``, else ``$XDG_CACHE_HOME/asseo-autopilot``,
else ``~/.cache/asseo-autopilot``; an unwritable folder only means no caching.
"""

from __future__ import annotations

import functools
import hashlib
import inspect
import json
import math
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

_PACKAGE = Path(__file__).resolve().parents[1]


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


def _store(path: Path, text: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile("w", dir=path.parent, delete=False, suffix=".tmp") as tmp:
            tmp.write(text)
        os.replace(tmp.name, path)
    except OSError:
        pass


def stored(name: str, key: Any, build: Callable[[], Any]) -> Any:
    """The JSON value (numbers, strings, lists, dicts) ``build()`` returns, from the disk cache when an entry for
    ``(name, key)`` and the current sources exists (the same key rule as :func:`compiled`); ``build`` is called
    only on a miss. For numeric results of a symbolic analysis (e.g. the zero dynamics at a trim point), so that
    a process which finds them cached needs no sympy."""
    path = _entry(name, key, ".json")
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        pass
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
