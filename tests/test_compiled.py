"""The law step compiled to C (autopilot.theory.compiled) against the Python fused step it is generated from, to the
bit, on random inputs that reach the throws, the throttle stops, the speed protection, the zero-g guard, the track
fade and the singularity (the raise path); CPython's float ``%`` and ``**`` on their edge cases; the translator's
refusals; a campaign's second law bound without translating; the host's selection; short flights c vs python."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import random_inputs

from autopilot.errors import UserInputError
from autopilot.host import law_backend
from autopilot.theory import compiled
from autopilot.laws.common.guidance import AltitudeHold, GuidedLaw, HeadingSelect
from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot
from autopilot.theory.fuse import fuse
from autopilot.laws.interface import SingularityReached, SurfaceLimits, TrimCommands
from autopilot.laws.paper.six_dof import HostAutopilot, HostConfig
from autopilot.models.derivatives import Derivatives

MODELS = Path(__file__).resolve().parents[1] / "jsbsim_models"
TRIM = TrimCommands(elevator_rad=-0.02, aileron_rad=0.001, rudder_rad=0.002, throttle_norm=0.6, vt_fps=400.0,
                    gamma_rad=0.0, psi_rad=0.3, alpha_rad=0.05)
LIMITS = (SurfaceLimits(-0.3, 0.2, 1.0), SurfaceLimits(-0.25, 0.25), SurfaceLimits(-0.3, 0.3))
needs_cc = pytest.mark.skipif(compiled.unavailable() is not None, reason=f"{compiled.unavailable()}: nothing compiles")


def _c(law):
    step, _ = compiled.compiled_step(law.step, (12, len(law.initial_state()), None, None))
    return step


def _compare(law, fast, inputs):
    """Every input through both steps: the same repr (floats to the bit, bools as bools) or the same exception and
    message. Returns the outputs of the inputs that did not raise, and the number that raised."""
    outs, raised = [], 0
    for s, x, gc, pc in inputs:
        try:
            ref = law.step(s, x, gc, pc)
        except SingularityReached as exc:
            with pytest.raises(SingularityReached) as got:
                fast(s, x, gc, pc)
            assert str(got.value) == str(exc)
            raised += 1
            continue
        got = fast(s, x, gc, pc)
        assert repr(got) == repr(ref), (s, x, gc, pc)
        outs.append(ref[0])
    return outs, raised


@needs_cc
@pytest.mark.parametrize("ac, cfg", [
    ("c172p", DirectHostConfig()), ("737", DirectHostConfig()), ("c172p", DirectHostConfig.robust()),
    ("737", DirectHostConfig(autothrottle=False, rudder="none")), ("c172p", DirectHostConfig(det_floor_g=0.5)),
], ids=["c172p", "737", "c172p-robust", "737-noAT-norudder", "c172p-detfloor"])
def test_compiled_direct_step_is_the_python_step_to_the_bit(ac, cfg):
    d = Derivatives.load(MODELS / ac / "derivatives.toml")
    law = HostDirectAutopilot(d, TRIM, LIMITS, cfg)
    fast = _c(law)
    inputs = list(random_inputs.host_inputs(law, 1500, 3, direct_layout=True))
    outs, _ = _compare(law, fast, inputs)
    # the branches were taken both ways: saturation (5), the speed protection's limit (9), the throttle stops (3),
    # the track fade's region (|n| < 0.6 g/V, output 4); the raise: test_the_raise_path_...
    g_over_v = law.nominal.g_over_V
    assert {o[5] for o in outs} == {True, False}
    assert {o[9] for o in outs} == ({True, False} if cfg.speed_protection is not None and cfg.autothrottle
                                    else {o[9] for o in outs})
    if cfg.autothrottle:
        assert any(o[3] in (0.0, 1.0) for o in outs) and any(0.0 < o[3] < 1.0 for o in outs)
    assert any(abs(o[4]) < 0.6 * g_over_v for o in outs) and any(abs(o[4]) > 0.6 * g_over_v for o in outs)


@needs_cc
@pytest.mark.parametrize("cfg", [HostConfig(), HostConfig.robust(), HostConfig(rudder="A4"),
                                 HostConfig(limits=False, autothrottle=False, guard=None)],
                         ids=["default", "robust", "A4", "bare"])
def test_compiled_two_loop_step_is_the_python_step_to_the_bit(cfg):
    d = Derivatives.load(MODELS / "f16" / "derivatives.toml")
    law = HostAutopilot(d, TRIM, LIMITS, cfg)
    fast = _c(law)
    outs, _ = _compare(law, fast, list(random_inputs.host_inputs(law, 1500, 5)))
    if cfg.guard is not None:
        assert {o[10] for o in outs} == {True, False}  # the zero-g guard active and not
    if cfg.limits:
        assert {o[11] for o in outs} == {True, False}  # saturated and not


@needs_cc
def test_the_raise_path_raises_the_python_exception_with_its_message():
    d = Derivatives.load(MODELS / "c172p" / "derivatives.toml")
    law = HostDirectAutopilot(d, TRIM, LIMITS)
    fast = _c(law)
    s = list(law.initial_state())
    # q_w + (g/V) cos(phi) = 0 exactly: phi = 90 deg, q = alpha_dot -> the zero-g singularity
    snap = (math.pi / 2, 0.0, 0.01, 0.0, 0.05, 0.01, 0.0, 0.0, 0.0, 0.3, 400.0, 10000.0)
    with pytest.raises(SingularityReached) as want:
        law.step(snap, tuple(s), 0.0, 0.3)
    before = fast.fallbacks
    with pytest.raises(SingularityReached) as got:
        fast(snap, tuple(s), 0.0, 0.3)
    assert str(got.value) == str(want.value) and "zero-g singularity" in str(got.value)
    assert fast.fallbacks == before + 1
    # an input that is not a tuple of floats goes to the Python step too (same result)
    level = (0.0,) + snap[1:10] + (400, 10000.0)
    assert repr(fast(level, tuple(s), 0, 0.0)) == repr(law.step(level, tuple(s), 0, 0.0))
    assert fast.fallbacks == before + 2


class _Arith:
    def __init__(self, k: float):
        self.k = k

    def step(self, a: float, b: float):
        k = self.k
        return (a % b, a ** b, (a * k) % (b - k), abs(a) ** b, min(a, b, k), max(a, b), a / b if b else -a,
                math.atan(a) if a > b > -1.0 or a < -2.0 else math.sqrt(abs(b)), a ** 2, b ** -1, (-a) ** 3.0)


@needs_cc
def test_float_remainder_and_power_follow_cpython():
    law = _Arith(0.7)
    py = fuse(_Arith.step, {}, instance=law).__get__(law)
    fast, _ = compiled.compiled_step(py, (None, None))
    values = [0.0, -0.0, 1.0, -1.0, 2.0, -2.0, 0.5, -0.5, 3.0, -3.5, 1e-300, -1e300, 7.25, 1e10, 0.7, -0.7]
    for a in values:
        for b in values:
            try:
                want = repr(py(a, b))
            except (ZeroDivisionError, ValueError, OverflowError) as exc:
                want = repr(exc)
            try:
                got = repr(fast(a, b))
            except (ZeroDivisionError, ValueError, OverflowError) as exc:
                got = repr(exc)
            assert got == want, (a, b)
    assert fast.fallbacks > 0  # the zero divisors, the complex powers, the overflows went to Python


class _Loop:
    def step(self, a: float):
        total = 0.0
        for i in range(3):
            total += a * i
        return (total,)


class _LoopLaw:
    def step(self, s, x, gamma_cmd_rad, psi_cmd_rad):
        total = 0.0
        for v in s:
            total += v
        return (total,), ()

    def initial_state(self):
        return ()


class _IsNone:
    def __init__(self):
        self.g = None

    def step(self, a: float):
        return (a if a is not None else 0.0,)


class _TupleLoop:
    def step(self, t):
        total = 0.0
        for v in t:
            total += v
        return (total,)


def test_the_translator_refuses_what_it_does_not_translate():
    law = _TupleLoop()
    with pytest.raises(compiled.Refused, match="For"):
        compiled.translate(fuse(_TupleLoop.step, {}, instance=law).__get__(law), (3,))
    law2 = _IsNone()
    with pytest.raises(compiled.Refused, match="comparison Is"):
        compiled.translate(fuse(_IsNone.step, {}, instance=law2).__get__(law2), (None,))
    with pytest.raises(compiled.Refused, match="not a fused step"):
        compiled.translate(_Loop().step, (None,))


@needs_cc
def test_a_loop_over_a_constant_range_is_unrolled_and_compiled():
    """``for i in range(3)`` (what the specializer unrolls: :func:`autopilot.theory.fuse.fuse`): straight-line code,
    translated, the same floats."""
    law = _Loop()
    py = fuse(_Loop.step, {}, instance=law).__get__(law)
    assert "for " not in py.__func__.__fused_source__
    fast, _ = compiled.compiled_step(py, (None,))
    for a in (-1.5, 0.0, 0.1, 7.0):
        assert repr(fast(a)) == repr(py(a)) == repr(_Loop.step(law, a))


def test_the_host_keeps_the_python_step_when_refused_or_off(monkeypatch):
    law = _LoopLaw()
    law.step = fuse(_LoopLaw.step, {}, instance=law).__get__(law)
    if compiled.unavailable() is None:
        with pytest.warns(RuntimeWarning, match="flying the Python law step"):
            step, backend, note = law_backend.select_step(law, 12)
        assert backend == "python" and step == law.step and "For" in note
    monkeypatch.setenv(law_backend.ENV, "0")
    assert law_backend.select_step(law, 12)[1:] == ("python", "AUTOPILOT_COMPILED=0")
    monkeypatch.setenv(law_backend.ENV, "maybe")
    with pytest.raises(UserInputError, match="AUTOPILOT_COMPILED='maybe'"):
        law_backend.select_step(law, 12)


@needs_cc
def test_a_second_law_of_the_same_structure_binds_its_constants_without_translating(monkeypatch):
    laws = [HostDirectAutopilot(Derivatives.load(MODELS / ac / "derivatives.toml"), TRIM, LIMITS)
            for ac in ("c172p", "737")]
    first = _c(laws[0])

    def no_translation(*_a, **_k):
        raise AssertionError("translated again")

    monkeypatch.setattr(compiled, "translate", no_translation)
    second = _c(laws[1])  # other derivatives, other folded constants: the same C module, other parameters
    assert type(first) is type(second)
    _compare(laws[1], second, list(random_inputs.host_inputs(laws[1], 300, 7, direct_layout=True)))


@needs_cc
def test_guidance_flies_around_the_compiled_inner_law():
    d = Derivatives.load(MODELS / "c172p" / "derivatives.toml")
    inner = HostDirectAutopilot(d, TRIM, LIMITS)
    law = GuidedLaw(inner, AltitudeHold(altitude_ft=10500.0), HeadingSelect(bank_max_rad=0.5, capture_s=2.0),
                    10000.0, 0.3)
    step, backend, _ = law_backend.select_step(law, 12)
    assert backend == "c"
    _compare(law, step, list(random_inputs.host_inputs(law, 300, 9)))


@pytest.mark.slow
@pytest.mark.jsbsim
@needs_cc
@pytest.mark.parametrize("flight", ["turn90.toml", "c172p-turn90.toml", "737-turn90.toml"])
def test_a_flight_logs_the_same_with_the_compiled_step(flight, monkeypatch):
    from autopilot.host import wiring
    from autopilot.scenarios.flight_file import load_flight

    plan = load_flight(Path(__file__).resolve().parents[1] / "runs" / flight).with_duration(8.0)
    logs = {}
    for flag in ("0", "1"):
        monkeypatch.setenv(law_backend.ENV, flag)
        res, _ = wiring.fly_plan(plan)
        assert res.summary["law_backend"] == ("python" if flag == "0" else "c")
        logs[flag] = res.log
    assert logs["0"].equals(logs["1"])  # every column, to the bit


class _FakeFDM:
    """Property readers that walk the track across 0 / 2 pi and a law with random outputs; every write recorded."""

    def __init__(self, seed):
        self.rng = random_inputs.np.random.default_rng(seed)
        self.values = [0.1 * (i + 1) for i in range(12)]
        self.written: list[tuple[str, float]] = []
        self.seen: list[tuple] = []

    def reads(self):
        return [(lambda i=i: self.values[i]) for i in range(12)]

    def writer(self, name):
        return lambda v: self.written.append((name, v))

    def step(self, s, x, g, p):
        self.seen.append((s, x, g, p))
        out = tuple(float(v) for v in self.rng.normal(0.0, 1.0, 6))
        return out, tuple(float(v) for v in self.rng.normal(0.0, 1.0, 3))


@needs_cc
def test_the_c_frame_is_the_python_frame_to_the_bit():
    from autopilot.host import cframe
    from autopilot.host.frame import frame_stepper

    runs = []
    for make in (frame_stepper, cframe.frame_stepper_c):
        fake = _FakeFDM(11)
        got = make(fake.reads(), fake.step, [fake.writer(a) for a in "ear"], [fake.writer("t0"), fake.writer("t1")],
                   (1 / 0.3, 1 / 0.7, -1 / 0.45), n_states=3, dt_s=1 / 120, psi_rad=0.1, psi_raw_prev_rad=0.1,
                   property_writes=[(5, fake.writer("prop"))])
        advance, state = got[0], got[1]
        if make is cframe.frame_stepper_c:
            assert got[2] == "c"
        x, frames = (0.0, 0.0, 0.0), []
        for k in range(400):
            fake.values = [float(v) for v in fake.rng.normal(0.0, 1.0, 12)]
            fake.values[9] = (0.05 * k) % (2 * math.pi)  # the raw track, wrapping every ~1 s of frames
            snap, out, x, ce, ca, cr = advance(x, 0.01 * k, -0.02 * k)
            frames.append((snap, out, x, ce, ca, cr, state()))
        runs.append((repr(frames), repr(fake.written), repr(fake.seen)))
    assert runs[0] == runs[1]


def test_without_a_compiler_the_python_step_flies(monkeypatch):
    d = Derivatives.load(MODELS / "c172p" / "derivatives.toml")
    law = HostDirectAutopilot(d, TRIM, LIMITS)
    monkeypatch.setattr(compiled, "compiler", lambda: None)
    step, backend, note = law_backend.select_step(law, 12)
    assert (step, backend, note) == (law.step, "python", "no C compiler found")
    summary: dict = {}
    law_backend.record(summary, backend, note, step)
    assert summary == {"law_backend": "python", "law_backend_note": "no C compiler found"}


@pytest.mark.slow
@pytest.mark.jsbsim
@needs_cc
def test_a_guided_flight_logs_the_same_with_the_compiled_step(tmp_path, monkeypatch):
    from autopilot.host import flight, wiring
    from autopilot.scenarios.flight_file import load_flight

    p = tmp_path / "g.toml"
    p.write_text('aircraft = "c172p"\nduration_s = 10\n[initial]\naltitude_ft = 4000\nspeed_kcas = 100\n'
                 '[[command]]\nt_s = 2\npsi_deg = 90\nrate_deg_s = 9\n'
                 '[guidance]\naltitude_hold = true\nheading_select = true\nbank_max_deg = 25\n')
    logs = {}
    for flag in ("0", "1"):
        monkeypatch.setenv(law_backend.ENV, flag)
        res = flight.fly(wiring.prepare(load_flight(p), inner_loop="auto"))
        assert res.summary["law_backend"] == ("python" if flag == "0" else "c")
        logs[flag] = res.log
    assert logs["0"].equals(logs["1"])


@needs_cc
def test_wrapped_laws_fly_their_python_wrappers_around_the_compiled_law():
    """The campaign's sensors (noise and a delay line: state in the wrapper) around guidance around the direct law:
    two twins with one seed, one flown in Python, one through the selection; the same outputs frame by frame."""
    from autopilot.campaign.sensors import SensedLaw

    d = Derivatives.load(MODELS / "c172p" / "derivatives.toml")

    def make():
        inner = HostDirectAutopilot(d, TRIM, LIMITS)
        guided = GuidedLaw(inner, AltitudeHold(altitude_ft=10500.0), None, 10000.0, 0.3)
        return SensedLaw(guided, {"angles_deg": 0.05, "rates_deg_s": 0.1, "vt_fps": 0.3, "h_ft": 1.0}, 7, 0.02,
                         1 / 120)

    py_law, c_law = make(), make()
    step, backend, note = law_backend.select_step(c_law, 12)
    assert backend == "c" and "SensedLaw, GuidedLaw" in note
    for s, x, gc, pc in random_inputs.host_inputs(py_law, 300, 13):
        assert repr(step(s, x, gc, pc)) == repr(py_law.step(s, x, gc, pc))
    assert law_backend.fallbacks(step) == 0


class _Throws:
    def __init__(self):
        self.limits = LIMITS
        self.gains = (0.5, -2.0, 3.0)

    def step(self, a: float, b: float):
        lo = self.limits[1].min_rad
        return (max(lo, min(a, self.limits[1].max_rad)), b * self.gains[-1] + self.gains[0])


@needs_cc
def test_a_known_tuple_read_at_a_constant_index_is_folded_and_compiled():
    """``self.limits[1].min_rad`` (the severe merge's aileron throw): folded by the specializer, so the step
    compiles instead of falling back to Python."""
    law = _Throws()
    py = fuse(_Throws.step, {}, instance=law).__get__(law)
    assert "self" not in py.__func__.__fused_source__.split(":", 1)[1]
    fast, _ = compiled.compiled_step(py, (None, None))
    for a in (-1.0, -0.1, 0.0, 0.2, 3.0):
        assert repr(fast(a, a + 1.0)) == repr(py(a, a + 1.0)) == repr(_Throws.step(law, a, a + 1.0))


@pytest.mark.parametrize("ac, cfg", [
    ("f16", HostConfig()), ("f16", HostConfig.robust()), ("c172p", DirectHostConfig()),
    ("c172p", DirectHostConfig.robust()), ("737", DirectHostConfig()), ("T38", DirectHostConfig()),
    ("c172p", DirectHostConfig.robust(alpha_dot="measured")),
], ids=["f16", "f16-robust", "c172p", "c172p-robust", "737", "T38", "c172p-incremental"])
def test_the_shipped_laws_translate(ac, cfg):
    """No compiler needed: a law edit that leaves the subset fails here (the host would fly Python with a warning)."""
    d = Derivatives.load(MODELS / ac / "derivatives.toml")
    law = (HostAutopilot if isinstance(cfg, HostConfig) else HostDirectAutopilot)(d, TRIM, LIMITS, cfg)
    tr = compiled.translate(law.step, (12, len(law.initial_state()), None, None))
    assert "ap_core" in tr.source and len(tr.params) == len(tr.sources) > 50


def test_a_bad_autopilot_compiled_value_is_one_line_exit_2_before_flying(tmp_path, capsys, monkeypatch):
    from autopilot.cli import main

    monkeypatch.setenv(law_backend.ENV, "sometimes")
    rc = main(["fly", str(Path(__file__).resolve().parents[1] / "runs" / "turn90.toml"), "--out",
               str(tmp_path / "o"), "--no-plots", "--quiet"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "AUTOPILOT_COMPILED='sometimes'" in err, err
    assert not (tmp_path / "o").exists()


class _HoldsList:
    def step(self, a: float):
        v = [a, 2.0 * a]
        return (v[0] + v[1],)


class _ReturnsList:
    def step(self, a: float):
        return [a, a]


def test_lists_are_only_unpacked_or_indexed():
    """A Python list (a row's ``return [..]``) held whole or returned would become a tuple in C: refused."""
    for cls, what in ((_HoldsList, "a list held in 'v'"), (_ReturnsList, "returns a list")):
        law = cls()
        with pytest.raises(compiled.Refused, match=what):
            compiled.translate(fuse(cls.step, {}, instance=law).__get__(law), (None,))



def _sign_row(src: str):
    ns: dict = {}
    exec(src, ns)  # noqa: S102 - the test's own source
    f = ns["_lambdifygenerated"]
    f.__lambdified_source__ = src
    return f


_POS_ROW = _sign_row("def _lambdifygenerated(x):\n    return (0.5*x + 1)\n")
_NEG_ROW = _sign_row("def _lambdifygenerated(x):\n    return (-0.5*x + 1)\n")


class _PosLaw:
    def step(self, a: float):
        return (_POS_ROW(a),)


class _NegLaw:
    def step(self, a: float):
        return (_NEG_ROW(a),)


@needs_cc
def test_rows_differing_only_in_a_literals_sign_get_their_own_translation():
    """Review finding: the rows' structure key masked a float literal with its sign, so ``-0.5*x + 1`` and
    ``0.5*x + 1`` (the tree applies the minus as an operation) could share the first one's translation."""
    assert compiled._row_key_of(_POS_ROW) != compiled._row_key_of(_NEG_ROW)
    for cls, want in ((_PosLaw, (2.0,)), (_NegLaw, (0.0,))):
        law = cls()
        py = fuse(cls.step, {}, instance=law).__get__(law)
        fast, _ = compiled.compiled_step(py, (None,))
        assert py(2.0) == fast(2.0) == want


def test_a_non_bool_constant_in_a_value_producing_and_or_is_refused():
    """Review finding: ``c and 0`` is 0 in Python (the constant), C gave its truth (False): refused now."""
    class B:
        def step(self, a: float):
            c = a > 0.0
            return (c and 0, c or 2, a * 1.0)
    law = B()
    py = fuse(B.step, {}, instance=law).__get__(law)
    with pytest.raises(compiled.Refused, match="value-producing and/or"):
        compiled.compiled_step(py, (None,))


_TINY = """#include <Python.h>
static struct PyModuleDef m = {PyModuleDef_HEAD_INIT, "@NAME@", NULL, -1, NULL};
PyMODINIT_FUNC PyInit_@NAME@(void) { PyObject *o = PyModule_Create(&m); if (o) PyModule_AddIntConstant(o, "k", @K@);
return o; }
"""


@needs_cc
def test_the_extension_cache_is_bounded_least_recently_loaded_first(tmp_path, monkeypatch):
    """Cap 2 modules: a, b compiled; a loaded again from disk by a new process (refreshing its mtime); c's compile
    removes b (the least recently loaded) with its .c, not a; a module already loaded still works after its files
    went, and a pruned one compiles again."""
    import os

    monkeypatch.setenv("ASSEO_AUTOPILOT_CACHE", str(tmp_path))
    monkeypatch.setattr(compiled, "MAX_MODULES", 2)
    names = {k: f"_aptest_{os.getpid()}_{k}" for k in "abcd"}
    src = {k: _TINY.replace("@NAME@", n).replace("@K@", str(i)) for i, (k, n) in enumerate(names.items())}
    mods = {k: compiled.build_module(names[k], src[k]) for k in "ab"}
    folder = compiled.cache_dir()

    def entries():
        return sorted({compiled._module_of(p.name) for p in folder.iterdir() if not p.name.startswith(".")})

    assert entries() == sorted(names[k] for k in "ab")
    for k, age_s in (("a", 600.0), ("b", 300.0)):  # a compiled before b
        for p in folder.glob(names[k] + ".*"):
            os.utime(p, (p.stat().st_mtime - age_s,) * 2)
    compiled._LOADED.pop(names["a"])  # a new process loads a from disk (no compiler needed: a hit)
    monkeypatch.setattr(compiled, "compiler", lambda: None)
    assert compiled.build_module(names["a"], src["a"]).k == 0
    monkeypatch.undo()
    monkeypatch.setenv("ASSEO_AUTOPILOT_CACHE", str(tmp_path))
    monkeypatch.setattr(compiled, "MAX_MODULES", 2)
    compiled.build_module(names["c"], src["c"])
    assert entries() == sorted(names[k] for k in "ac")
    assert mods["b"].k == 1  # loaded before its files went
    compiled._LOADED.pop(names["b"])
    assert compiled.build_module(names["b"], src["b"]).k == 1  # compiled again (a is now the oldest: it goes)
    assert entries() == sorted(names[k] for k in "bc")
