"""Layering (the developers' brief): arrows one way, theory -> models -> laws -> host -> identification/apps -> CLI.

An AST scan of every module (imports at any depth: inside functions too, relative imports resolved, and
``importlib.import_module`` / ``__import__`` of a literal name) checks that no layer imports one above it; in
particular nothing under ``autopilot/host`` imports ``autopilot.identification`` or ``autopilot.margins``, even
lazily: the host identifies through an injected :class:`~autopilot.host.derivatives_provider.DerivativesProvider`
(registered by ``autopilot/__init__.py``), and the checks below show that the provider handed in is the one used.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

from autopilot.errors import UserInputError

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "autopilot"

ABOVE_HOST = frozenset({"identification", "margins", "campaign", "compare", "cli", "simulation", "paper_study",
                        "testing", "__main__"})
"""Packages above the host: identification, the apps and harnesses, the CLI."""

FORBIDDEN: dict[str, frozenset[str]] = {
    "theory": frozenset({"models", "laws", "host", "scenarios", "output", "metrics"}) | ABOVE_HOST,
    "models": frozenset({"laws", "host", "scenarios", "output"}) | ABOVE_HOST,
    "laws": frozenset({"host", "scenarios", "output"}) | ABOVE_HOST,
    "host": ABOVE_HOST,
}
"""Layer -> the top-level subpackages of ``autopilot`` it must not import."""


def imported_modules(source: str, package: str) -> list[tuple[int, str]]:
    """``(line, absolute module name)`` of every import in ``source`` (a module of ``package``), at any depth;
    ``from autopilot import x`` counts as ``autopilot.x``; literal ``importlib.import_module`` / ``__import__``."""
    out: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module == "autopilot" or (node.level and not node.module):
                out += [(node.lineno, f"{module}.{a.name}") for a in node.names]
            else:
                out.append((node.lineno, module))
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if name in ("import_module", "__import__") and isinstance(node.args[0].value, str):
                out.append((node.lineno, node.args[0].value))
    return out


def violations(layer: str) -> list[str]:
    """``path:line module`` of every import from ``autopilot/<layer>`` into a package it must not import."""
    bad = []
    for path in sorted((PACKAGE / layer).rglob("*.py")):
        rel = path.relative_to(ROOT)
        package = ".".join(rel.with_suffix("").parts[:-1])
        for line, module in imported_modules(path.read_text(), package):
            parts = module.split(".")
            if parts[0] == "autopilot" and len(parts) > 1 and parts[1] in FORBIDDEN[layer]:
                bad.append(f"{rel}:{line} {module}")
    return bad


def test_the_scan_finds_lazy_relative_and_dynamic_imports():
    """The scanner itself: each way of importing identification from a host module is found."""
    src = ("import math\n"
           "def f():\n    from autopilot.identification.identify import identify\n"
           "def g():\n    from ..margins import loop\n"
           "def h():\n    import importlib\n    importlib.import_module('autopilot.margins.analysis')\n"
           "from autopilot import identification\n"
           "import autopilot.campaign.flights\n")
    found = sorted(m for _, m in imported_modules(src, "autopilot.host"))
    assert found == sorted(["math", "autopilot.identification.identify", "autopilot.margins", "importlib",
                            "autopilot.margins.analysis", "autopilot.identification",
                            "autopilot.campaign.flights"]), found


def test_no_host_module_imports_identification_or_margins_even_lazily():
    bad = [v for v in violations("host") if v.split()[-1].split(".")[1] in ("identification", "margins")]
    assert bad == [], bad


@pytest.mark.parametrize("layer", sorted(FORBIDDEN))
def test_no_layer_imports_one_above_it(layer):
    assert violations(layer) == [], violations(layer)


def test_importing_the_host_loads_no_identification():
    """The default provider is resolved on first use: a fresh interpreter that imports the flight loop and the
    plugin has not imported identification or the margins."""
    probe = ("import sys, autopilot.host.flight, autopilot.host.plugin, autopilot.host.wiring\n"
             "print(sorted(m for m in sys.modules if m.startswith(('autopilot.identification', "
             "'autopilot.margins'))))")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=300, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]", done.stdout


def test_the_registered_default_is_identifications_with_the_margins_rule_and_an_explicit_one_wins():
    import autopilot  # noqa: F401 - registers the default
    from autopilot.host import derivatives_provider
    from autopilot.identification.provider import IdentificationProvider
    from autopilot.margins.pole_rule import with_pole_choice

    default = derivatives_provider.resolve()
    assert isinstance(default, IdentificationProvider) and derivatives_provider.resolve() is default
    assert isinstance(default, derivatives_provider.DerivativesProvider)
    assert default._choose_gamma_poles is with_pole_choice  # noqa: SLF001 - the injected rule
    other = Recording(default)
    assert derivatives_provider.resolve(other) is other


def test_a_provider_without_a_pole_rule_says_so():
    from autopilot.identification.provider import IdentificationProvider

    with pytest.raises(RuntimeError, match="no pole rule"):
        IdentificationProvider().choose_gamma_poles(None, None, None, "identified", None)


def test_plugin_refuses_a_provider_that_is_not_one():
    from autopilot.host.plugin import AttachConfig

    with pytest.raises(UserInputError, match="derivatives_provider = 42; allowed: None or an object with identify"):
        AttachConfig(derivatives_provider=42)


class Recording:
    """A provider that delegates to another and records what the host asked of it."""

    def __init__(self, inner):
        self.inner, self.calls = inner, []

    def identify(self, fdm, altitude_ft, speed_kcas, gamma_deg, *, method):
        self.calls.append(("identify", fdm.name, altitude_ft, speed_kcas, method))
        return self.inner.identify(fdm, altitude_ft, speed_kcas, gamma_deg, method=method)

    def linearize_here(self, fdm, surface_gains, meta):
        self.calls.append(("linearize_here", fdm.name))
        return self.inner.linearize_here(fdm, surface_gains, meta)

    def choose_gamma_poles(self, plan, fdm, derivatives, source, law_choice):
        self.calls.append(("choose_gamma_poles", fdm.name))
        return self.inner.choose_gamma_poles(plan, fdm, derivatives, source, law_choice)


@pytest.mark.jsbsim
@pytest.mark.slow
def test_prepare_identifies_through_the_injected_provider():
    """The f16 away from its stored reference condition (12000 ft / 380 KCAS): ``prepare`` identifies through
    the provider handed in (configured aircraft: no pole rule), and the law flies on what it returned."""
    from autopilot.host import flight, wiring
    from autopilot.host.derivatives_provider import resolve
    from autopilot.scenarios.flight_file import FlightPlan

    rec = Recording(resolve())
    plan = FlightPlan(name="t", aircraft="f16", altitude_ft=12000.0, speed_kcas=380.0, duration_s=1.0)
    host = flight.prepare(plan, law_factory=wiring.factory(), provider=rec)
    assert rec.calls == [("identify", "f16", 12000.0, 380.0, "fglinearization")]
    assert host.derivatives_source.startswith("identified at 12000 ft, 380 KCAS")


@pytest.mark.jsbsim
@pytest.mark.slow
def test_plugin_engagement_identifies_through_the_injected_provider():
    """``autopilot.attach(fdm, derivatives_provider=...)``: the engagement's identification on the copy (trim-copy
    and state-copy) goes through the provider given; at the stored file's condition (4000 ft / 100 KCAS) the
    plugin with ``method="auto"``, as ``autopilot fly``, takes the file and identifies nothing."""
    import autopilot
    from autopilot.host.jsbsim_adapter import FDM
    from autopilot.host.derivatives_provider import resolve

    for mode, expect, h_ft, kcas, method in (("trim-copy", ["identify"], 5000.0, 95.0, "central"),
                                             ("state-copy", ["identify", "linearize_here"], 5000.0, 95.0, "central"),
                                             ("trim-copy", [], 4000.0, 100.0, "auto")):
        fdm = FDM("c172p")
        fdm.trim(h_ft, kcas, 0.0, 0.0)
        rec = Recording(resolve())
        ap = autopilot.attach(fdm, identification=mode, derivatives_provider=rec, method=method)
        assert ap.engage(), ap.status_reason
        assert [c[0] for c in rec.calls] == expect, rec.calls


def test_only_the_cli_imports_the_cli():
    """The CLI is the top: no package below it imports ``autopilot.cli`` (its modules import each other)."""
    bad = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT)
        if rel.parts[1] in ("cli", "__main__.py"):
            continue
        package = ".".join(rel.with_suffix("").parts[:-1])
        bad += [f"{rel}:{line} {m}" for line, m in imported_modules(path.read_text(), package)
                if m == "autopilot.cli" or m.startswith("autopilot.cli.")]
    assert bad == [], bad


KNOWN_CYCLES: list[set[str]] = []
"""Package cycles left: none. (The last, identification <-> margins, ended when the law-shape rule moved beside
the margins' loop model it evaluates, ``margins/pole_rule.py``, and is injected into identification's provider by
the package's top level.)"""


def test_no_new_package_cycles():
    """The package graph (every import, lazy ones too) has no cycle but :data:`KNOWN_CYCLES`."""
    graph: dict[str, set[str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(ROOT)
        if len(rel.parts) < 3:
            continue  # the package's top level (the composition root) and __main__
        src = rel.parts[1]
        package = ".".join(rel.with_suffix("").parts[:-1])
        for _, m in imported_modules(path.read_text(), package):
            parts = m.split(".")
            if parts[0] == "autopilot" and len(parts) > 1 and parts[1] != src:
                graph.setdefault(src, set()).add(parts[1].removesuffix(".py"))

    def reach(a):
        seen, todo = set(), [a]
        while todo:
            for b in graph.get(todo.pop(), ()):
                if b not in seen:
                    seen.add(b)
                    todo.append(b)
        return seen

    r = {a: reach(a) for a in graph}
    cycles = {frozenset({a} | {b for b in r[a] if a in r.get(b, ())}) for a in graph if a in r[a]}
    assert sorted(map(sorted, cycles)) == sorted(map(sorted, KNOWN_CYCLES)), cycles
