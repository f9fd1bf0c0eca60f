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
