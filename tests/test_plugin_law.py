"""The plugin flies what ``autopilot fly`` flies: engaged from the user's own trim at a flight file's condition, its
law is fly's law there -- the same derivatives (stored file or identification, at the measured condition rounded to
:data:`~autopilot.host.plugin.IDENTIFICATION_GRID`), the same law shape of the identification-time pole rule on an
aircraft without a configuration (``autopilot.margins.pole_rule``, the same cache key), the same configuration,
poles, protections and stall speed; in JSBSim's turbulence or a steady wind, the turbulence configuration a
campaign there flies. ``benchmarks/compare_plugin_law.py`` prints every parameter of both laws.
"""

from __future__ import annotations

import dataclasses
import math

import pytest

from autopilot.conventions import KT_TO_FPS
from autopilot.errors import UserInputError

HDG_DEG = 150.0


def _user_fdm(aircraft: str, h_ft: float, kcas: float, turbulence: bool = False, wind_fps: float = 0.0):
    """The user's own session: the project's variant as a plain FGFDMExec (the same airframe fly flies, so the
    laws compare), IC, engine, run_ic, JSBSim's own trim; then the atmosphere the user sets."""
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM(aircraft).raw
    fdm["ic/h-sl-ft"], fdm["ic/vc-kts"], fdm["ic/gamma-deg"], fdm["ic/psi-true-deg"] = h_ft, kcas, 0.0, HDG_DEG
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    fdm.do_trim(1)
    if turbulence:  # MIL-F-8785C moderate, as a campaign's "moderate" sets it
        fdm["atmosphere/turb-type"] = 3
        fdm["atmosphere/turbulence/milspec/severity"] = 4
        fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = 30.0 * KT_TO_FPS
    if wind_fps:
        fdm["atmosphere/wind-north-fps"] = wind_fps
    return fdm


def _fly_host(aircraft: str, h_ft: float, kcas: float, turbulence: bool = False, commands=(), duration_s=1.0):
    """What ``autopilot fly`` builds for the flight file at that condition (with ``turbulence``: what a campaign in
    turbulence, wind or noise builds, the robust bases, as ``autopilot margins --robust``)."""
    from autopilot.host import wiring
    from autopilot.scenarios.flight_file import FlightPlan

    plan = FlightPlan(name="t", aircraft=aircraft, duration_s=duration_s, altitude_ft=h_ft, speed_kcas=kcas,
                      heading_deg=HDG_DEG, commands=tuple(commands))
    kw = {}
    if turbulence:
        from autopilot.laws.direct.six_dof import DirectHostConfig
        from autopilot.laws.paper.six_dof import HostConfig

        kw = {"config": HostConfig.robust(), "direct_config": DirectHostConfig.robust(), "turbulence": True}
    return wiring.prepare(plan, **kw)


def _poles(holder) -> dict[str, tuple[complex, ...]]:
    g = holder.gains
    return {k: tuple(complex(z) for z in getattr(g, k)) for k in
            ("gamma_error_poles", "psi_error_poles", "gamma_reference_poles", "psi_reference_poles")}


SHAPE_KEYS = ("pole_rule", "inner_loop", "alpha_dot", "alpha_blend_tau_s", "gamma_error_radius_rad_s",
              "gamma_error_pattern", "gamma_error_poles", "psi_error_poles", "autothrottle_k_p_per_fps",
              "autothrottle_k_i_per_ft", "control_unit", "aircraft")
"""The derivatives' meta keys that shape the law (the pole rule's choice, :func:`autopilot.host.wiring._shaped`)."""


def assert_same_law(fly_law, plugin_law, rel: float = 1e-3, derivatives_rel: float = 0.0) -> None:
    """The plugin's law is fly's: class and selection, derivatives (values to ``derivatives_rel``, 0: the same
    floats; the rule's shape in meta), the whole configuration, the poles (from those derivatives and, where a pole
    schedule scales them, the engagement's measured dynamic pressure against fly's trim: ``rel``), the speed
    protection that flies with its stall speed."""
    lf, lp = getattr(fly_law, "inner", fly_law), getattr(plugin_law, "inner", plugin_law)
    assert type(lp) is type(lf)
    assert getattr(getattr(lp, "selection", None), "representation", None) == \
        getattr(getattr(lf, "selection", None), "representation", None)
    for name in lf.nominal.field_names():  # the same grid point: the same stored file or identification
        a, b = getattr(lf.nominal, name), getattr(lp.nominal, name)
        assert b == a if derivatives_rel == 0.0 else b == pytest.approx(a, rel=derivatives_rel, abs=1e-6), name
    assert {k: lp.nominal.meta.get(k) for k in SHAPE_KEYS} == {k: lf.nominal.meta.get(k) for k in SHAPE_KEYS}
    # the configuration; its poles where a pole schedule has scaled them by the dynamic pressure: below
    if getattr(lf.config, "gains", None) is not None and getattr(lp.config, "gains", None) is not None:
        assert dataclasses.replace(lp.config, gains=lf.config.gains) == lf.config
        pf, pp = _poles(lf.config), _poles(lp.config)
        for k in pf:
            assert max(abs(a - b) / abs(a) for a, b in zip(pf[k], pp[k])) < rel, (k, pf[k], pp[k])
    else:
        assert lp.config == lf.config
    pf, pp = _poles(lf.law), _poles(lp.law)
    for k in pf:
        assert max(abs(a - b) / abs(a) for a, b in zip(pf[k], pp[k])) < rel, (k, pf[k], pp[k])
    sf, sp = lf._speed_protection, lp._speed_protection  # noqa: SLF001 - what flies
    assert (sf is None) == (sp is None)
    if sf is not None:
        assert dataclasses.replace(sp, stall_speed_fps=0.0) == dataclasses.replace(sf, stall_speed_fps=0.0)
        assert sp.stall_speed_fps == pytest.approx(sf.stall_speed_fps, rel=rel, abs=1e-9)
    assert lp.trim.stall_speed_fps == pytest.approx(lf.trim.stall_speed_fps, rel=rel, abs=1e-9)


@pytest.mark.jsbsim
@pytest.mark.slow
def test_unconfigured_aircraft_plugin_flies_flys_shaped_law_through_a_gamma_and_a_track_step():
    """pa28 (no project configuration) at 5000 ft / 105 KCAS: the pole rule's shape (four-fold real gamma error
    poles at 3.48 rad/s; the default shape's pattern at 3.13 rad/s before) flies in the plugin as in fly, and a
    0.5-deg gamma step then a 5-deg track step hold as fly's do."""
    import autopilot
    from autopilot.scenarios.flight_file import Command

    cmds = (Command(t_s=5.0, gamma_deg=0.5, rate_deg_s=1.0), Command(t_s=15.0, psi_deg=HDG_DEG + 5.0, rate_deg_s=3.0))
    host = _fly_host("pa28", 5000.0, 105.0, commands=cmds, duration_s=35.0)
    fdm = _user_fdm("pa28", 5000.0, 105.0)
    ap = autopilot.attach(fdm, "pa28")
    assert ap.engage(), ap.status_reason
    assert ap.configuration == "calm"
    assert "gamma_error_radius_rad_s" in host.law.nominal.meta  # the rule chose a shape here
    assert_same_law(host.law, ap.law)

    from autopilot.host import flight

    res = flight.fly(host)
    hz = int(round(1.0 / fdm.get_delta_t()))
    for k in range(35 * hz):
        if k == 5 * hz:
            ap.command(gamma_deg=0.5, rate_deg_s=1.0)
        if k == 15 * hz:
            ap.command(psi_deg=HDG_DEG + 5.0, rate_deg_s=3.0)
        ap.run()
    s, f = ap.summary(), res.summary
    assert res.completed and f["held"], f
    assert s["completed"] and s["held"], (s["status_reason"], s["engagements"][0]["held_reason"])
    # measured: fly gamma_dev 0.047 deg, psi_dev 0.039 deg; plugin 0.045 / 0.033 deg (its references start from
    # the measured state, fly's from the commands); the same law within 25 % + 0.005 deg of fly's figures
    for key in ("gamma_dev_deg", "psi_dev_deg", "max_abs_beta_deg"):
        assert s[key] <= 1.25 * f[key] + 0.005, (key, s[key], f[key])
    assert math.degrees(fdm["flight-path/gamma-rad"]) == pytest.approx(0.5, abs=0.01)
    assert math.degrees(fdm["flight-path/psi-gt-rad"]) == pytest.approx(HDG_DEG + 5.0, abs=0.05)
    assert s["engagements"][0]["pole_rule"] == [host.law.nominal.meta["pole_rule"]]


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("aircraft, h_ft, kcas", [("c172p", 4000.0, 100.0), ("f16", 10000.0, 400.0)])
def test_configured_aircraft_plugin_law_is_flys_calm_and_in_turbulence(aircraft, h_ft, kcas):
    """Configured aircraft (the c172p's scheduled direct law, the f16's shaped one) at their stored condition: in
    calm air fly's calm law; in JSBSim's moderate turbulence, or a steady 20-ft/s wind, the turbulence
    configuration (robust bases, the aircraft's [autopilot.turbulence] keys) with the trim's measured stall speed;
    ``turbulence=False`` keeps the calm law whatever the atmosphere. With ``method="auto"`` (fly's: the stored
    file) the same derivatives; with the default central differences they agree to 2e-3 (measured against the
    FGLinearization files: c172p 7.4e-4, Z_alpha; f16 1.9e-5, L_beta), the poles to 1e-3."""
    import autopilot

    calm, turb = _fly_host(aircraft, h_ft, kcas).law, _fly_host(aircraft, h_ft, kcas, turbulence=True).law
    assert getattr(turb, "inner", turb).trim.stall_speed_fps > 0.0  # the turbulence law's floor needs it
    cases = ((dict(), {}, calm, "calm"), (dict(turbulence=True), {}, turb, "turbulence (JSBSim turbulence"),
             (dict(wind_fps=20.0), {}, turb, "turbulence (steady wind 20 ft/s"),
             (dict(turbulence=True), {"turbulence": False}, calm, "calm (asked for)"))
    for atmosphere, config, expect, configuration in cases:
        for method, d_rel in (("auto", 0.0), ("central", 2e-3)):
            ap = autopilot.attach(_user_fdm(aircraft, h_ft, kcas, **atmosphere), aircraft, method=method, **config)
            assert ap.engage(), ap.status_reason
            assert ap.configuration.startswith(configuration), ap.configuration
            assert_same_law(expect, ap.law, derivatives_rel=d_rel)


def test_identification_plan_is_the_flight_file_at_the_rounded_condition():
    from autopilot.host.plugin import identification_plan

    p = identification_plan("pa28", 5003.7, 104.8, math.radians(-0.01), math.radians(-0.4), 1.0 / 120.0)
    assert (p.altitude_ft, p.speed_kcas, p.gamma_deg, p.heading_deg) == (5000.0, 105.0, 0.0, 0.0)
    assert repr(p.gamma_deg) == "0.0" and repr(p.heading_deg) == "0.0"  # no -0.0: the pole rule's key is a repr
    p = identification_plan("pa28", 2996.0, 90.26, math.radians(3.02), math.radians(209.6), 0.01, "central")
    assert (p.altitude_ft, p.speed_kcas, p.gamma_deg, p.heading_deg, p.derivatives) == \
        (3000.0, 90.5, 3.0, 210.0, "central")
    assert p.autopilot == {} and p.guidance == {} and p.dt_s == 0.01
    assert identification_plan("pa28", 5000.0, 100.0, math.radians(14.0), 0.0, 0.01).gamma_deg == 10.0


@pytest.mark.parametrize("key, value, allowed", [("turbulence", "yes", "None, True, False"),
                                                 ("method", "fglinearization", "central, auto, identify")])
def test_attach_config_bad_turbulence_or_method_is_one_line(key, value, allowed):
    from autopilot.host.plugin import AttachConfig

    with pytest.raises(UserInputError, match=f"{key} = {value!r}; allowed: {allowed}$"):
        AttachConfig(**{key: value})


@pytest.mark.jsbsim
@pytest.mark.parametrize("props, turbulent", [
    ({}, False),  # JSBSim's defaults: turb-type 3 (milspec) at severity 0, no 20-ft wind, no wind
    ({"atmosphere/turb-type": 3, "atmosphere/turbulence/milspec/severity": 3}, True),
    ({"atmosphere/turb-type": 4, "atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps": 25.0}, True),
    ({"atmosphere/turb-type": 1, "atmosphere/turb-gain": 1.0}, True),
    ({"atmosphere/turb-type": 2, "atmosphere/turb-gain": 0.0}, False),
    ({"atmosphere/turb-type": 0, "atmosphere/turbulence/milspec/severity": 6}, False),  # the model off
    ({"atmosphere/wind-east-fps": 0.05}, False),  # below WIND_MIN_FPS: what a trim leaves is 2e-13
    ({"atmosphere/wind-down-fps": -2.0}, True),
])
def test_which_atmosphere_engages_the_turbulence_configuration(props, turbulent):
    import autopilot
    from autopilot.host.jsbsim_adapter import FDM

    fdm = FDM("c172p")
    for k, v in props.items():
        fdm.set(k, v)
    on, why = autopilot.attach(fdm)._atmosphere()  # noqa: SLF001 - the decision alone, without an engagement
    assert on is turbulent, why
    assert why.startswith("turbulence (" if turbulent else "calm"), why
