"""The direct law (Z_de out of the inversion): Theorem 1 on the ideal model, exact identities, the law's closed loop
on the ideal aircraft, and the zero-sideslip rudder for Y_dr = 0."""

from __future__ import annotations

from dataclasses import replace

import sympy as sp

from autopilot.models import ideal_aircraft as ia


def test_direct_system_relative_degrees_and_no_zero_dynamics():
    an = ia.direct_system().decoupling()
    assert an.relative_degrees == (2, 2)
    assert an.order == 6 == an.system.n
    assert not an.has_zero_dynamics


def test_direct_system_D_and_det_exact():
    an = ia.direct_system().decoupling()
    n = ia.q_w + ia.g_over_V * sp.cos(ia.phi)
    expected_D = sp.Matrix([[ia.Mbar_de * ia.Z_alpha * sp.cos(ia.phi), -ia.Lbar_da * n * sp.sin(ia.phi)],
                            [ia.Mbar_de * ia.Z_alpha * sp.sin(ia.phi), ia.Lbar_da * n * sp.cos(ia.phi)]])
    assert sp.simplify(an.D - expected_D) == sp.zeros(2, 2)
    # The det D = L_da Mbar_de Z_alpha (q_w + (g/V) cos(phi)), here with the plus sign exactly.
    assert sp.simplify(an.det_D - ia.Lbar_da * ia.Mbar_de * ia.Z_alpha * n) == 0
    assert len(an.singular_set.factors) == 1
    assert sp.simplify(an.singular_set.factors[0] - n) == 0
    # Z_de is gone from the model entirely.
    assert ia.Z_de not in an.system.params
    assert all(ia.Z_de not in e.free_symbols for e in list(an.f_star) + list(an.D))


# ---------------------------------------------------------------------------- the law on the ideal aircraft
import math  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
import random_inputs  # noqa: E402

from autopilot.laws.interface import Snapshot  # noqa: E402
from autopilot.models.real_aircraft import alpha_dot_a1b  # noqa: E402
from autopilot.laws.direct.law import DirectAutopilot, DirectGains, rhp_zero  # noqa: E402
from autopilot.laws.direct import sideslip_rudder  # noqa: E402
from autopilot.errors import UserInputError  # noqa: E402
from autopilot.models.derivatives import Derivatives  # noqa: E402
from autopilot.scenarios.paper_profiles import figure_profile  # noqa: E402

ROOT = __import__("pathlib").Path(__file__).resolve().parents[1]


def _derivs(ac: str) -> Derivatives:
    return Derivatives.load(ROOT / "jsbsim_models" / ac / "derivatives.toml")


def _ideal_rhs(law: DirectAutopilot, gcmd, pcmd):
    """Ideal aircraft of direct_system (Z_de = 0) plus the controller state, as one continuous system."""
    c = law.constants

    def f(t, x):
        q_w, q, p, phi, gamma, psi = x[:6]
        xc = x[6:]
        snap = Snapshot(q_w_rad_s=q_w, q_rad_s=q, p_rad_s=p, r_rad_s=0.0, phi_rad=phi, beta_rad=0.0,
                        gamma_rad=gamma, psi_rad=psi)
        out = law.step(snap, xc, gcmd(t), pcmd(t))
        s, co = math.sin(phi), math.cos(phi)
        plant = (c.Z_alpha * (q - q_w) + c.g_over_V * p * s,
                 c.Mbar_q * q + c.Mbar_qw * q_w + c.Mbar_phi * (co - 1.0) + c.Mbar_de * out.elevator_rad,
                 c.Lbar_p * p + c.Lbar_phi * s + c.Lbar_da * out.aileron_rad,
                 p, q_w * co - c.g_over_V * s * s, q_w * s + c.g_over_V * s * co)
        return np.array(plant + out.state_dot)

    return f


def test_closed_loop_poles_on_the_ideal_model_are_the_chosen_ones():
    law = DirectAutopilot(_derivs("c172p"))
    zero = lambda t: 0.0  # noqa: E731
    f = _ideal_rhs(law, zero, zero)
    x0 = np.zeros(6 + len(law.state_names))
    keep = [i for i in range(len(x0)) if i != 6 + law.state_names.index("beta_int_rad_s")]
    J = np.zeros((len(x0), len(x0)))
    for j in range(len(x0)):
        e = np.zeros(len(x0))
        e[j] = 1e-6
        J[:, j] = (f(0.0, x0 + e) - f(0.0, x0 - e)) / 2e-6
    ev = list(np.linalg.eigvals(J[np.ix_(keep, keep)]))
    g = law.gains
    want = g.gamma_error_poles + g.psi_error_poles + g.gamma_reference_poles + g.psi_reference_poles
    assert len(ev) == len(want) == 14
    # the characteristic polynomial (the psi error poles are a four-fold pole, whose eigenvalues a 1e-10 error in
    # the Jacobian spreads by ~1e-2: the polynomial's coefficients are well conditioned)
    got, exp = np.real(np.poly(ev)), np.real(np.poly(want))
    np.testing.assert_allclose(got, exp, rtol=1e-5, atol=0)


def test_ideal_model_follows_eq31_reference_and_decouples():
    """On the model it was derived from, the law follows its reference models exactly (Fig. 3c, 40-deg bank)."""
    law = DirectAutopilot(_derivs("737"))
    prof = figure_profile("3c", law.gV)
    f = _ideal_rhs(law, prof.gamma_cmd_rad, prof.psi_cmd_rad)
    x = np.zeros(6 + len(law.state_names))
    dt, worst = 0.01, [0.0, 0.0]
    for k in range(int(40.0 / dt)):
        t = k * dt
        k1 = f(t, x); k2 = f(t + dt / 2, x + dt / 2 * k1); k3 = f(t + dt / 2, x + dt / 2 * k2)  # noqa: E702
        k4 = f(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        worst[0] = max(worst[0], abs(x[4] - x[6]))    # gamma - gamma_ref
        worst[1] = max(worst[1], abs(x[5] - x[10]))   # psi - psi_ref
    assert max(abs(x[3]), 0.0) < math.radians(60)
    assert worst[0] < 1e-7 and worst[1] < 1e-7


def test_pole_choice_from_rhp_zero():
    from autopilot.host.selection import paper_zero_dynamics

    for ac, approx in (("c172p", 15.1), ("737", 6.8), ("T38", 9.8)):
        d = _derivs(ac)
        z = rhp_zero(d.ideal())
        assert z == pytest.approx(approx, abs=0.1)
        # the same number as the engine's zero dynamics of Eq. 18 at trim
        assert z == pytest.approx(max(e.real for e in paper_zero_dynamics(d).eigenvalues), rel=1e-9)
    assert rhp_zero(_derivs("f16").ideal()) is None
    g737 = DirectGains.for_aircraft(6.783)
    assert max(abs(z) for z in g737.gamma_error_poles) == pytest.approx(1.21 * 6.783 / 3, rel=1e-2)
    with pytest.raises(UserInputError, match="4 poles"):
        DirectGains(gamma_error_poles=(-1.0, -1.0, -1.0))


# ---------------------------------------------------------------------------- the Y_dr = 0 rudder
def test_sideslip_rudder_relative_degree_and_D():
    an = sideslip_rudder.lateral_system().decoupling()
    assert an.relative_degrees == (1,)
    Yb, Yp, Yr, Lb, Lp, Lr, Lda, Ldr, Nb, Np, Nr, Nda, Ndr, a0 = sideslip_rudder._PARAMS
    assert sp.simplify(an.D[0, 0] - ((a0 - Yp) * Ldr - (1 + Yr) * Ndr)) == 0


def test_rudder_choice_per_aircraft():
    for ac in ("737", "T38"):
        ch = sideslip_rudder.choose_rudder(_derivs(ac))
        assert ch.form == "yaw-moment-pid" and "Y_dr = 0" in ch.reason
        with pytest.raises(UserInputError, match="Y_dr"):
            sideslip_rudder.choose_rudder(_derivs(ac), "beta-hold")
    # A4 is defined on the c172p and f16 but leaves negative yaw stiffness: not used.
    for ac in ("c172p", "f16"):
        ch = sideslip_rudder.choose_rudder(_derivs(ac))
        assert ch.form == "yaw-moment-pid" and "yaw stiffness under A4" in ch.reason
    assert sideslip_rudder.choose_rudder(_derivs("c172p"), "beta-hold").form == "beta-hold"


# ---------------------------------------------------------------------------- gain scheduling
def test_scheduled_law_equals_the_law_designed_at_each_grid_point_and_interpolates_between():
    from autopilot.laws.direct.law import ScheduledDirectAutopilot

    d = _derivs("737")
    d2 = d.scaled({"M_de": 1.2, "L_da": 0.8, "N_dr": 1.1, "Z_alpha": 0.9})
    sched = ScheduledDirectAutopilot(d, [(20000.0, d), (25000.0, d2)])
    s = Snapshot(0.01, 0.02, 0.03, 0.01, 0.3, 0.002, 0.01, 0.2)
    x = (0.01, 0.0, 0.0, 0.001, 0.1, 0.01, 0.0, 0.002, 0.001)
    for h, dd in ((20000.0, d), (25000.0, d2), (40000.0, d2)):     # beyond the grid: clamped
        fixed = DirectAutopilot(dd, gains=sched.gains).step(s, x, 0.02, 0.3)
        got = sched.step_at(s, x, 0.02, 0.3, h)
        for name in ("elevator_rad", "aileron_rad", "rudder_rad"):
            assert getattr(got, name) == pytest.approx(getattr(fixed, name), rel=1e-12, abs=1e-14)
    mid = sched.schedule.at(22500.0)[0]
    lo, hi = sched.schedule.at(20000.0)[0], sched.schedule.at(25000.0)[0]
    assert mid == pytest.approx(tuple(0.5 * (a + b) for a, b in zip(lo, hi)), rel=1e-12)
    with pytest.raises(UserInputError, match="two points"):
        ScheduledDirectAutopilot(d, [(20000.0, d)])


# ---------------------------------------------------------------------------- host wrapper: fused step
@pytest.mark.parametrize("ac, overrides", [
    ("c172p", {}), ("737", {}), ("T38", {}), ("c172p", {"alpha_dot": "blend"}), ("c172p", {"rudder": "beta-hold"}),
    ("737", {"rudder": "none", "limits": False}), ("737", {"autothrottle": False}),
    ("c172p", {"speed_protection": None}), ("737", {"det_floor_g": 0.5}), ("c172p", "robust"),
])
def test_host_direct_step_adds_only_trim_limits_and_antiwindup_to_the_law(ac, overrides):
    """HostDirectAutopilot.step on random inputs that reach the throws, the throttle stops and the speed protection's
    limits: unsaturated, its surfaces are trim + DirectAutopilot.step (the 5-DOF form, on a Snapshot) at the limited
    gamma command and the floored q_w; saturated, they sit at the throws and the integrators hold (anti-windup);
    the throttle is the autothrottle's PI clipped to [0, 1]."""
    from autopilot.laws.interface import SingularityReached
    from autopilot.laws.interface import SurfaceLimits, TrimCommands
    from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot

    d = _derivs(ac)
    tc = TrimCommands(elevator_rad=-0.02, aileron_rad=0.001, rudder_rad=0.002, throttle_norm=0.6, vt_fps=400.0,
                      gamma_rad=0.0, psi_rad=0.3, alpha_rad=0.05)
    limits = (SurfaceLimits(-0.3, 0.2), SurfaceLimits(-0.25, 0.25), SurfaceLimits(-0.3, 0.3))
    cfg = DirectHostConfig.robust() if overrides == "robust" else DirectHostConfig(**overrides)
    # the track fade and bank protection change the aileron on purpose (tests/test_law_sources.py checks them)
    cfg = replace(cfg, track_fade=None)
    overrides = {} if overrides == "robust" else overrides
    law = HostDirectAutopilot(d, tc, limits, cfg)
    seen = set()
    for s, x, gc, pc in random_inputs.host_inputs(law, 3000, 5, direct_layout=True):
        phi, p_, q, r, alpha, alpha_dot, beta, _bd, gamma, psi, vt, _h = s
        if cfg.alpha_dot == "blend":
            c = law.law.constants
            alpha_dot = (alpha_dot_a1b(q, alpha - tc.alpha_rad, phi, 0.0, c.Z_alpha, 0.0, c.g_over_V)
                         + (alpha - x[-1]) / cfg.alpha_blend_tau_s)
        q_w = q - alpha_dot
        n = q_w + law.law.gV * math.cos(phi)
        floor = cfg.det_floor_g * law.law.gV
        if abs(n) < floor:
            q_w = math.copysign(floor, n if n != 0 else 1.0) - law.law.gV * math.cos(phi)
        snap = Snapshot(q_w_rad_s=q_w, q_rad_s=q, p_rad_s=p_, r_rad_s=r, phi_rad=phi, beta_rad=beta, gamma_rad=gamma,
                        psi_rad=psi)
        try:
            got = law.step(s, x, gc, pc)
        except SingularityReached:
            with pytest.raises(SingularityReached):
                law.law.step(snap, x[:9], gc, pc)
            continue
        out, xd = got
        ref = law.law.step(snap, x[:9], out[8], pc)  # out[8]: the (speed-protection) limited gamma command
        surf = (tc.elevator_rad + ref.elevator_rad, tc.aileron_rad + ref.aileron_rad, tc.rudder_rad + ref.rudder_rad)
        sat = out[5]
        if cfg.limits:
            clipped = tuple(min(max(v, lim.min_rad), lim.max_rad) for v, lim in zip(surf, limits))
            assert out[:3] == pytest.approx(clipped, abs=1e-15)
            assert sat == (clipped != surf)
        else:
            assert out[:3] == pytest.approx(surf, abs=1e-15) and not sat
        held = tuple(0.0 if i in (3, 7, 8) else v for i, v in enumerate(ref.state_dot)) if sat else ref.state_dot
        assert xd[:9] == pytest.approx(held, abs=1e-15)
        if cfg.autothrottle:
            e_v = tc.vt_fps - vt
            assert out[3] == pytest.approx(min(max(x[9] + cfg.autothrottle_gains.k_p_per_fps * e_v, 0.0), 1.0))
        else:
            assert out[3] == x[9]
        seen.update({("sat", sat), ("limited", out[9]), ("thr", out[3] in (0.0, 1.0))})
    if overrides.get("limits", True):
        assert ("sat", True) in seen and ("sat", False) in seen
    if overrides.get("autothrottle", True):
        assert ("thr", True) in seen
    if overrides.get("autothrottle", True) and "speed_protection" not in overrides:
        assert ("limited", True) in seen
