"""The disk cache of compiled laws (autopilot.theory.codecache): a second process gets the same function from the
stored source without deriving it again, a different key derives anew, and a damaged entry is rebuilt."""

from __future__ import annotations

import numpy as np
import sympy as sp

from autopilot.theory import codecache


def _build_counter(calls):
    x, y = sp.symbols("x y")

    def build():
        calls.append(1)
        return sp.lambdify([x, y], [sp.sin(x) * y + sp.cos(x * y) ** 2, sp.sqrt(1 + x * x) - y], modules="math",
                           cse=True)

    return build


def test_cached_function_is_the_built_one_and_is_not_derived_again(tmp_path, monkeypatch):
    monkeypatch.setenv("ASSEO_AUTOPILOT_CACHE", str(tmp_path))
    calls: list[int] = []
    f1 = codecache.compiled("demo", (1.5, 2), _build_counter(calls))
    f2 = codecache.compiled("demo", (1.5, 2), _build_counter(calls))  # as a new process would: from the file
    assert len(calls) == 1 and len(list(tmp_path.iterdir())) == 1
    rng = np.random.default_rng(0)
    for a, b in rng.normal(0, 2, (50, 2)):
        assert f1(a, b) == f2(a, b)  # the same source: the same floats
    codecache.compiled("demo", (1.5, 3), _build_counter(calls))
    assert len(calls) == 2


def test_a_damaged_entry_is_derived_again(tmp_path, monkeypatch):
    monkeypatch.setenv("ASSEO_AUTOPILOT_CACHE", str(tmp_path))
    calls: list[int] = []
    codecache.compiled("demo", (), _build_counter(calls))
    (entry,) = tmp_path.iterdir()
    entry.write_text("def broken(:\n")
    f = codecache.compiled("demo", (), _build_counter(calls))
    assert len(calls) == 2 and f(0.0, 1.0) == [1.0, 0.0]


def test_stored_value_is_built_once_and_read_back(tmp_path, monkeypatch):
    monkeypatch.setenv("ASSEO_AUTOPILOT_CACHE", str(tmp_path))
    calls: list[int] = []

    def build():
        calls.append(1)
        return {"eigenvalues": [[-0.5, 17.9], [-0.5, -17.9]], "verdict": "stable"}

    v1 = codecache.stored("demo_value", (1.0, "x"), build)
    v2 = codecache.stored("demo_value", (1.0, "x"), build)
    assert v1 == v2 and len(calls) == 1
    (entry,) = tmp_path.iterdir()
    entry.write_text("{not json")  # damaged: built again
    assert codecache.stored("demo_value", (1.0, "x"), build) == v1 and len(calls) == 2


def test_cached_zero_dynamics_equal_the_engine(tmp_path, monkeypatch):
    """The selection's zero dynamics read back from the cache are the engine's, to the bit, and give the same
    verdict (f16 stable, c172p unstable: the project's derivatives)."""
    monkeypatch.setenv("ASSEO_AUTOPILOT_CACHE", str(tmp_path))
    from autopilot.host import selection
    from autopilot.host.variants import MODELS_DIR
    from autopilot.models.derivatives import Derivatives

    for aircraft, verdict in (("f16", "stable"), ("c172p", "unstable")):
        d = Derivatives.load(MODELS_DIR / aircraft / "derivatives.toml")
        c = d.ideal(rudder="auto")
        an = selection._paper_analysis()
        from autopilot.models import ideal_aircraft

        direct = an.zero_dynamics([0.0] * an.system.n, params=ideal_aircraft.param_values(c, tuple(an.system.params)))
        first = selection.paper_zero_dynamics(d)      # computed and stored
        again = selection.paper_zero_dynamics(d)      # read back
        for z in (first, again):
            assert z.verdict == direct.verdict == verdict
            np.testing.assert_array_equal(z.eigenvalues, direct.eigenvalues)
            np.testing.assert_array_equal(z.matrix, direct.matrix)
            np.testing.assert_array_equal(z.basis, direct.basis)
            assert z.state_names == direct.state_names and z.describe() == direct.describe()


# ------------------------------------------------------------------------------------------------ bounded caches
def _entry_files(folder, names_mtimes):
    import os

    for name, mtime in names_mtimes:
        f = folder / name
        f.write_text(name)
        os.utime(f, (mtime, mtime))


def test_prune_removes_the_least_recently_used_entries_beyond_the_cap(tmp_path):
    """LRU by mtime: with a cap of 3 of 5 modules (each a .so and its .c, one entry), the two oldest go with both
    files; an interrupted build older than STALE_S goes, a fresh one and a subfolder stay."""
    import os
    import time

    from autopilot.theory.compiled import _module_of

    now = time.time()
    for k in range(5):  # module k used k hours ago ... the .c written earlier than the .so
        t = now - 3600.0 * (5 - k)
        _entry_files(tmp_path, [(f"_aplaw_{k}.cpython-311-x86_64-linux-gnu.so", t),
                                (f"_aplaw_{k}.cpython-311-x86_64-linux-gnu.c", t - 10.0)])
    stale, fresh = tmp_path / ".build-old", tmp_path / ".build-new"
    stale.mkdir()
    fresh.mkdir()
    os.utime(stale, (now - 2 * codecache.STALE_S, now - 2 * codecache.STALE_S))
    _entry_files(tmp_path, [("tmpab12.tmp", now - 2 * codecache.STALE_S)])
    (tmp_path / "c").mkdir()
    assert codecache.prune(tmp_path, 3, _module_of) == 2
    left = sorted(p.name for p in tmp_path.iterdir())
    assert left == sorted([".build-new", "c"] + [f"_aplaw_{k}.cpython-311-x86_64-linux-gnu.{x}"
                                                 for k in (2, 3, 4) for x in ("so", "c")]), left
    assert codecache.prune(tmp_path, 3, _module_of) == 0  # at the cap: nothing more


def test_code_cache_store_prunes_and_a_hit_keeps_an_entry(tmp_path, monkeypatch):
    """Cap 3: entries a, b, c stored; a is read (a hit refreshes it); d's store removes b, the least recently used,
    not a (its next read is a hit, b's a miss)."""
    import os

    monkeypatch.setenv("ASSEO_AUTOPILOT_CACHE", str(tmp_path))
    monkeypatch.setattr(codecache, "MAX_ENTRIES", 3)
    monkeypatch.setattr(codecache, "PRUNE_EVERY", 1)
    built: list[str] = []

    def value(name):
        return lambda: built.append(name) or {"v": name}

    for name in "abc":
        codecache.stored("demo", name, value(name))
    paths = {name: codecache._entry("demo", name, ".json") for name in "abc"}
    for k, name in enumerate("abc"):  # written in that order, 10 minutes apart
        t = 1_000_000_000.0 + 600.0 * k
        os.utime(paths[name], (t, t))
    assert codecache.stored("demo", "a", value("a")) == {"v": "a"} and built == ["a", "b", "c"]  # a hit
    codecache.stored("demo", "d", value("d"))
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        codecache._entry("demo", n, ".json").name for n in "acd")
    codecache.stored("demo", "a", value("a"))
    codecache.stored("demo", "b", value("b"))
    assert built == ["a", "b", "c", "d", "b"]
