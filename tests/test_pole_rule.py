"""The pole rule of aircraft without a configuration (:mod:`autopilot.margins.pole_rule`): the gamma error
poles chosen by the elevator loop's margins at trim.

* its numpy margins against a loop whose answer is known in closed form (no JSBSim);
* its claim, checked by ``autopilot margins`` (python-control): on two discovered aircraft at their cruise the chosen
  poles give the elevator loop >= 6 dB both ways, >= 45 deg and >= 0.1 s, where the former fixed 0.4 did not;
* prediction and flight agree on a discovered aircraft flown with those poles (delays about the all-loop delay
  margin, elevator gains about its gain margins).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from autopilot.margins import pole_rule
from autopilot.margins.loop import LawModel, LoopAtTrim, PlantModel


def _elevator_integrator(K: float, dt: float) -> LoopAtTrim:
    """The elevator loop ``L(z) = K dt / (z - 1)``, the other three loops stable and decoupled (gain 1 / s)."""
    gains = np.array([K, 1.0, 1.0, 1.0])
    plant = PlantModel(A=np.zeros((1, 1)), B=np.zeros((1, 4)), C=np.zeros((12, 1)), D=np.zeros((12, 4)),
                       s0=np.zeros(12), dt_fdm_s=dt, integrators={})
    law = LawModel(Ac=np.zeros((0, 0)), Bc=np.zeros((0, 12)), Br=np.zeros((0, 2)), Cc=np.zeros((4, 0)),
                   Dc=np.zeros((4, 12)), Dr=np.zeros((4, 2)), x0=(), u0=np.zeros(4), x_dot0=np.zeros(0),
                   state_names=())
    return LoopAtTrim(Ag=np.eye(4), Bg=dt * np.diag(gains), Cg=-np.eye(4), Br=np.zeros((4, 2)), Dr=np.zeros((4, 2)),
                      dt_s=dt, plant=plant, law=law, law_name="test", state_names=tuple(f"x{i}" for i in range(4)),
                      snapshot_matrix=np.zeros((12, 4)))


@pytest.mark.parametrize("K", [5.0, 20.0, 60.0, 150.0])
def test_rule_margins_of_a_known_loop(K):
    """``L = K dt / (z - 1)``: |L| = 1 at 2 sin(w dt / 2) = K dt, PM = 90 deg - w dt / 2, delay margin PM / w
    (the rule's grid of 300 frequencies: within 0.3 deg and 1 %); unstable for a gain above 2 / (K dt), so +-6 dB
    holds for K dt < 1 only (at 120 Hz: K = 150 fails it, 1.9 dB, with 51 deg of phase margin)."""
    dt = 1.0 / 120.0
    m = pole_rule._elevator_margins(_elevator_integrator(K, dt))  # noqa: SLF001 - the rule's own margins
    w = 2.0 / dt * math.asin(K * dt / 2.0)
    pm = 90.0 - math.degrees(w * dt / 2.0)
    assert m["stable"]
    assert m["phase_margin_deg"] == pytest.approx(pm, abs=0.3)
    assert m["delay_margin_s"] == pytest.approx(math.radians(pm) / w, rel=0.01)
    assert m["gain_ok"] == (2.0 / (K * dt) > max(pole_rule.GAIN_CHECKS))
    assert pole_rule._meets(m) == (m["gain_ok"] and pm >= 45.0 and math.radians(pm) / w >= 0.1)  # noqa: SLF001


@pytest.mark.parametrize("z, default, top", [(20.0, 6.0, 6.0), (8.0, 3.2, 4.0), (3.3, 1.5, 1.65), (None, 4.0, 6.0)])
def test_candidate_radii(z, default, top):
    """From the default ``clip(0.4 z, 1.5, 6)`` down in 10 % steps to 0.28 of it, then up to ``min(6, z / 2)``
    (4 rad/s default and 6 at most without a RHP zero); +-6 dB in the gain checks."""
    radii, d = pole_rule.candidate_radii(z)
    assert d == pytest.approx(default)
    down = radii[:pole_rule.N_DOWN + 1]
    assert down[0] == pytest.approx(default) and np.allclose(np.array(down[1:]) / down[:-1], pole_rule.RADIUS_RATIO)
    up = radii[pole_rule.N_DOWN + 1:]
    assert all(default < w <= top + 1e-9 for w in up) and (not up or up[-1] / pole_rule.RADIUS_RATIO > top)
    assert 20 * math.log10(max(pole_rule.GAIN_CHECKS)) == pytest.approx(6.0)
    assert 20 * math.log10(min(pole_rule.GAIN_CHECKS)) == pytest.approx(-6.0)


# ------------------------------------------------------------------------------------------------ JSBSim
def _cruise_plan(aircraft: str):
    from autopilot.campaign.fleet import _cruise
    from autopilot.margins.run import condition_plan

    h, v = _cruise(aircraft)
    return condition_plan(aircraft, h, v)


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("aircraft", ["A320", "global5000"])
def test_chosen_poles_meet_the_elevator_margins(aircraft):
    """At the fleet cruise the rule's gamma error poles give the elevator loop (the others closed) >= 6 dB both ways,
    >= 45 deg and >= 0.1 s by ``autopilot margins`` (python-control); the former fixed 0.4 gave 30.8 deg / 0.054 s
    (A320) and 23.6 deg / 0.039 s (global5000). The rule's own numpy phase margin is the tool's within 1 deg."""
    pytest.importorskip("control")
    from dataclasses import replace

    from autopilot.host import wiring
    from autopilot.laws.direct.law import _PATTERN4, rhp_zero
    from autopilot.margins.analysis import margins
    from autopilot.margins.loop import loop_at_trim
    from autopilot.margins.run import margins_at

    plan = _cruise_plan(aircraft)
    pt = margins_at(plan)
    record = pt.extra.get("pole_rule", "")
    assert "gamma error poles at" in record and "meets 6 dB / 45 deg / 0.1 s" in record, record
    fdm = pt.extra["fdm"]
    host = wiring.prepare(plan, fdm=fdm)
    law = host.law.law
    radius = host.derivatives.meta["gamma_error_radius_rad_s"]
    assert radius < pole_rule.candidate_radii(rhp_zero(law.constants))[1]  # slower than the former default
    scale = max(abs(z) for z in _PATTERN4) * radius
    assert max(abs(complex(z)) for z in law.gains.gamma_error_poles) == pytest.approx(scale, rel=1e-9)
    e = pt.margins.loops["elevator"]
    assert min(e.gain_margin_db, -e.gain_reduction_margin_db) >= 6.0, e
    assert e.phase_margin_deg >= 45.0 and e.delay_margin_s >= 0.1, e
    own = pole_rule._elevator_margins(pt.loop)  # noqa: SLF001
    assert own["phase_margin_deg"] == pytest.approx(e.phase_margin_deg, abs=1.0)
    # the former fixed fraction, same aircraft and condition: short of 45 deg
    cfg = replace(wiring.discovered_direct_base(host.derivatives), gamma_radius_rad_s=None)
    old = margins(loop_at_trim(wiring.prepare(plan, fdm=fdm, direct_config=cfg))).loops["elevator"]
    assert old.phase_margin_deg < 45.0, old


@pytest.mark.jsbsim
@pytest.mark.slow
def test_prediction_and_flight_agree_on_a_discovered_aircraft():
    """The A320 (no project configuration) at its cruise, with the rule's poles: the flown law behind a delay of
    0.7 and 1.5 x the all-loop delay margin, and with the elevator's gain at 0.7 and 1.3 x its gain margins (dB),
    holds or departs as the linear loop predicts (measured: 13 of 13 with every surface, ``--verify``)."""
    pytest.importorskip("control")
    from autopilot.margins.run import margins_at
    from autopilot.margins.verify import checks

    plan = _cruise_plan("A320")
    pt = margins_at(plan)
    cs = checks(plan, pt.loop, pt.margins, actuators=("elevator",), fdm=pt.extra.get("fdm"))
    assert {("delay", True), ("delay", False)} <= {(c.kind, c.predicted_holds) for c in cs}
    bad = [c.as_dict() for c in cs if not c.agrees]
    assert not bad, bad


# ------------------------------------------------------------------------------------------------ the law shape
def test_shape_meta_builds_the_law_it_names():
    """What the rule stores (:func:`pole_rule._shape_meta`) is what the host builds
    (:func:`autopilot.host.wiring.discovered_direct_base`): the gamma pattern x the radius, the alpha_dot source,
    the psi error poles and the autothrottle's PI; the default shape stores no poles (the law's own pattern)."""
    from autopilot.host import wiring
    from autopilot.laws.direct.law import _PATTERN4
    from autopilot.models.derivatives import Derivatives

    assert pole_rule.GAMMA_PATTERNS["pattern"] == _PATTERN4
    d = Derivatives(**{n: 0.0 for n in Derivatives.field_names()}, meta={"aircraft": "pa28"})
    psi = (complex(-1.5), complex(-1.5), complex(-1.5), complex(-1.5))
    meta = pole_rule._shape_meta("real4", "measured", 2.5, psi, (0.02, 0.002))  # noqa: SLF001
    cfg = wiring.discovered_direct_base(dataclasses.replace(d, meta={**d.meta, **meta}))
    assert cfg.gamma_radius_rad_s == 2.5 and cfg.alpha_dot == "measured"
    assert cfg.gamma_error_poles == (complex(-2.5),) * 4 and cfg.psi_error_poles == psi
    assert (cfg.autothrottle_gains.k_p_per_fps, cfg.autothrottle_gains.k_i_per_ft) == (0.02, 0.002)
    plain = wiring.discovered_direct_base(dataclasses.replace(
        d, meta={**d.meta, **pole_rule._shape_meta("pattern", "blend", 2.5)}))  # noqa: SLF001
    assert plain.gamma_error_poles is None and plain.psi_error_poles is None and plain.alpha_dot == "blend"
    assert wiring.discovered_direct_base(d).gamma_radius_rad_s is None
    slow = wiring.discovered_direct_base(dataclasses.replace(
        d, meta={**d.meta, **pole_rule._shape_meta("real4", "blend-2s", 2.5)}))  # noqa: SLF001
    assert slow.alpha_dot == "blend" and slow.alpha_blend_tau_s == 2.0
    assert plain.alpha_blend_tau_s == 0.1  # the discovered base's default filter


def test_score_orders_the_requirements():
    """Every requirement met ranks first; then the count of the nine (four loops' gain and phase, the all-loop
    delay)."""
    ok = {"stable": True, "gain_ok": True, "phase_margin_deg": 50.0, "delay_margin_s": 0.2}
    low = dict(ok, phase_margin_deg=40.0)
    full = {"loops": [ok] * 4, "delay_s": 0.12, "stable": True}
    assert pole_rule._score(full) == (1, 9, 4)  # noqa: SLF001
    assert pole_rule._score(dict(full, delay_s=0.09)) == (0, 8, 4)  # noqa: SLF001
    assert pole_rule._score(dict(full, loops=[ok, low, ok, ok])) == (0, 8, 3)  # noqa: SLF001


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("aircraft, shape", [
    ("pa28", "pattern real4"),          # the short period at its zero: no radius of the default pattern kept 45 deg
    ("t6texan2", "psi x0."),            # the aileron loop set the all-loop delay margin (0.060 s)
    ("c172r", "autothrottle"),          # the throttle loop (43.6 deg against the engine's lag)
    ("Concorde", "alpha_dot blend-2s"),  # elevons: 20.7 deg and 5.1 dB in the elevator loop
    ("c310", "in place of the paper"),   # the paper's two loops: elevator 33.7 deg, all loops 0.057 s
])
def test_chosen_shape_meets_every_target(aircraft, shape):
    """At the fleet cruise the rule's law shape gives every loop >= 6 dB both ways and >= 45 deg, and all loops
    together >= 0.1 s of delay margin, by ``autopilot margins`` (python-control), where the radius alone left
    pa28 39.1 deg (elevator), t6texan2 0.060 s (all loops), c172r 43.6 deg (throttle), Concorde 20.7 deg and the
    c310 (the paper's two loops) 33.7 deg."""
    pytest.importorskip("control")
    from autopilot.margins.run import REQUIREMENTS, margins_at

    pt = margins_at(_cruise_plan(aircraft))
    record = pt.extra.get("pole_rule", "")
    assert shape in record and "meets every target" in record, record
    assert not pt.shortfalls(), pt.shortfalls()
    for a, lm in pt.margins.loops.items():
        assert min(lm.gain_margin_db, -lm.gain_reduction_margin_db) >= REQUIREMENTS["gain_margin_db"], (a, lm)
        assert lm.phase_margin_deg >= REQUIREMENTS["phase_margin_deg"], (a, lm)
    assert pt.margins.simultaneous.delay_margin_s >= REQUIREMENTS["delay_margin_s"]


@pytest.mark.jsbsim
@pytest.mark.slow
def test_prediction_and_flight_agree_on_a_shaped_aircraft():
    """The pa28 with the rule's shape (four-fold real gamma error pole): behind a delay of 0.7 and 1.5 x the
    all-loop delay margin the flight holds or departs as the linear loop predicts (the delay checks only: the
    elevator's gain checks are the A320's above; with them measured 95 s on the loaded machine)."""
    pytest.importorskip("control")
    from autopilot.margins.run import margins_at
    from autopilot.margins.verify import checks

    plan = _cruise_plan("pa28")
    pt = margins_at(plan)
    assert "pattern real4" in pt.extra.get("pole_rule", "")
    cs = checks(plan, pt.loop, pt.margins, actuators=(), fdm=pt.extra.get("fdm"))
    assert {("delay", True), ("delay", False)} <= {(c.kind, c.predicted_holds) for c in cs}
    bad = [c.as_dict() for c in cs if not c.agrees]
    assert not bad, bad


def test_the_rules_cache_key_follows_the_law_choice_sources(monkeypatch):
    """The rule's disk-cache key changes when a source its choice depends on changes, the zero-dynamics selection
    (host/selection.py, which a hand list of files had left out) among them, and not otherwise."""
    from pathlib import Path

    pole_rule._host_sources_digest.cache_clear()
    before = pole_rule._host_sources_digest()
    real = Path.read_bytes

    def edited(self):
        data = real(self)
        return data + b"\n# edited" if self.as_posix().endswith("host/selection.py") else data

    monkeypatch.setattr(Path, "read_bytes", edited)
    pole_rule._host_sources_digest.cache_clear()
    try:
        assert pole_rule._host_sources_digest() != before
    finally:
        monkeypatch.undo()
        pole_rule._host_sources_digest.cache_clear()
    assert pole_rule._host_sources_digest() == before
