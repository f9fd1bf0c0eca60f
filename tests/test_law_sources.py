"""Each 6-DOF extension of the laws checked against its source equation on random states (issue 11, item 4).

The host laws compose single sources (the engine's Eq. 14 / 21 / 29, A1b, the guard, the reference model); these
tests check what each extension adds against an independent derivation from the paper's equations:

* the two-loop law's yaw-moment-pd rudder against A1a and A1e, differentiated here with sympy;
* the error form with integral action against Eq. 24 (the engine's f* and D, pinned to the paper's Eq. 27 in
  ``test_theory_paper.py``): the closed loop's gamma''' and psi''' are the designed error dynamics;
* model following: zero correction on the ideal manifold, and ``w1 + k (q_w_ref - q_w)`` into Eq. 21 otherwise;
* the lift-model alpha_dot against A1b plus the complementary correction;
* the zero-g guard's barrier holds whenever the guard acts;
* the scheduled direct law equals the fixed one where the schedule is flat, and keeps its beta-hold rudder.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from autopilot.laws.interface import SurfaceLimits, TrimCommands
from autopilot.laws.paper.inner_loop import inner_law
from autopilot.laws.paper.outer_loop import error_form_law
from autopilot.laws.paper.six_dof import HostAutopilot, HostConfig
from autopilot.models import ideal_aircraft as ia
from autopilot.models.derivatives import Derivatives
from autopilot.models.real_aircraft import alpha_dot_a1b

MODELS = Path(__file__).resolve().parents[1] / "jsbsim_models"
D = Derivatives.load(MODELS / "f16" / "derivatives.toml")
TRIM = TrimCommands(elevator_rad=-0.0186, aileron_rad=0.001, rudder_rad=-0.002, throttle_norm=0.31,
                    vt_fps=D.V0_fps, gamma_rad=0.0, psi_rad=0.3, alpha_rad=D.alpha0_rad)
OPEN = (SurfaceLimits(-10.0, 10.0), SurfaceLimits(-10.0, 10.0), SurfaceLimits(-10.0, 10.0))
I = HostAutopilot.state_names.index
O = HostAutopilot.output_names.index


def _random_case(rng, law):
    s = (rng.uniform(-0.8, 0.8), rng.normal(0, 0.2), rng.normal(0, 0.05), rng.normal(0, 0.05),
         TRIM.alpha_rad + rng.normal(0, 0.02), rng.normal(0, 0.02), rng.normal(0, 0.01), rng.normal(0, 0.02),
         rng.normal(0, 0.05), 0.3 + rng.normal(0, 0.3), TRIM.vt_fps + rng.normal(0, 5), 10000.0)
    x = tuple(v + rng.normal(0, 0.02) for v in law.initial_state())
    return tuple(map(float, s)), tuple(map(float, x)), float(rng.normal(0, 0.05)), float(0.3 + rng.normal(0, 0.3))


def test_yaw_moment_pd_rudder_gives_the_designed_sideslip_dynamics_under_a1a_a1e():
    """beta_ddot from A1a (Y_dr dr and Y_betadot left out, as the law's model does) and A1e (with the law's rudder,
    its aileron, p_dot = w2 of the ideal inner loop) equals -2 zeta w beta_dot - w^2 beta, to 1e-9."""
    beta, p, r, phi, pdot, rdot, betadot = sp.symbols("beta p r phi pdot rdot betadot", real=True)
    d = D
    gV = d.g_over_V
    beta_dot_a1a = -r + d.alpha0_rad * p + gV * sp.sin(phi) - d.Y_p * p - d.Y_r * r - d.Y_beta * beta
    # total derivative along the motion: beta' = betadot, p' = pdot, r' = rdot, phi' = p
    beta_ddot = (sp.diff(beta_dot_a1a, beta) * betadot + sp.diff(beta_dot_a1a, p) * pdot
                 + sp.diff(beta_dot_a1a, r) * rdot + sp.diff(beta_dot_a1a, phi) * p)
    f = sp.lambdify((beta, p, r, phi, pdot, rdot, betadot), beta_ddot, "math")
    cfg = HostConfig(limits=False, inner_tracking_1_s=0.0, alpha_dot="measured", autothrottle=False, guard=None)
    law = HostAutopilot(D, TRIM, OPEN, cfg)
    w, z = cfg.beta_omega_rad_s, cfg.beta_zeta
    rng = np.random.default_rng(11)
    for _ in range(200):
        s, x, gc, pc = _random_case(rng, law)
        out, _ = law.step(s, x, gc, pc)
        dr, da = out[2] - TRIM.rudder_rad, out[1] - TRIM.aileron_rad
        b, pp, rr, ph, bd = s[6], s[1], s[3], s[0], s[7]
        r_dot = d.N_r * rr + d.N_p * pp + d.N_beta * b + d.N_dr * dr + d.N_da * da          # A1e
        got = f(b, pp, rr, ph, out[O("w2_rad_s2")], r_dot, bd)
        assert got == pytest.approx(-2 * z * w * bd - w * w * b, abs=1e-9)


def test_error_form_with_integral_gives_the_designed_error_dynamics_on_eq24():
    """On Eq. 24 (gamma''' = f*_1 + D_1 [w2, w3]), the generated law's (w2, w3) give
    e''' = -(k3 e'' + k2 e' + k1 e + k0 int e) + y_ref''' with e'' from Eq. 30, for random states and gains."""
    an = ia.outer_loop_system(extended=True).decoupling()
    names = [s.name for s in an.system.states]
    args = list(an.system.states) + list(an.system.params)
    fstar = sp.lambdify(args, list(an.f_star), "math")
    Dm = sp.lambdify(args, an.D.tolist(), "math")
    ydd = sp.lambdify(args, [blk[2] for blk in an.Q_blocks], "math")
    rng = np.random.default_rng(3)
    for i in range(100):
        if i % 25 == 0:  # 4 random gain sets (each one is compiled), 25 random states each
            kg = tuple(float(v) for v in rng.uniform(0.5, 30.0, 4))
            kp = tuple(float(v) for v in rng.uniform(0.1, 5.0, 4))
            fn = error_form_law(kg, kp)
        st = dict(phi=rng.uniform(-1, 1), p=rng.normal(0, 0.3), q_w=rng.uniform(0.02, 0.2), w1=rng.normal(0, 0.1),
                  gamma=rng.normal(0, 0.1), psi=rng.normal(0, 1))
        gV = 0.047
        x = [st[n] for n in names] + [gV]
        gd, pd, eg, ep, ig, ip = rng.normal(0, 0.05, 6)
        ref = rng.normal(0, 0.05, 6)  # gamma_ref rate, acc, jerk; psi_ref rate, acc, jerk
        det = -(st["q_w"] + gV * math.cos(st["phi"]))
        w = fn(st["phi"], st["p"], st["q_w"], st["w1"], gd, pd, eg, ep, ig, ip, *ref, det, gV)
        third = np.array(fstar(*x)) + np.array(Dm(*x)) @ np.array(w)
        g2, p2 = ydd(*x)
        want_g = ref[2] - kg[0] * (g2 - ref[1]) - kg[1] * (gd - ref[0]) - kg[2] * eg - kg[3] * ig
        want_p = ref[5] - kp[0] * (p2 - ref[4]) - kp[1] * (pd - ref[3]) - kp[2] * ep - kp[3] * ip
        assert third == pytest.approx([want_g, want_p], rel=1e-9, abs=1e-9)


def test_model_following_is_eq21_on_the_ideal_manifold_and_corrects_off_it():
    """With q_w_ref = q_w and p_ref = p the inner loop is the engine's Eq. 21 exactly; off them, Eq. 21 receives
    w1 + k (q_w_ref - q_w) and w2 + k (p_ref - p)."""
    cfg = HostConfig(limits=False, alpha_dot="measured", autothrottle=False, guard=None, q_feedback=False)
    law = HostAutopilot(D, TRIM, OPEN, cfg)
    c = law.constants
    eq21 = inner_law(c)
    k = cfg.inner_tracking_1_s
    rng = np.random.default_rng(5)
    for on_manifold in (True, False):
        for _ in range(50):
            s, x, gc, pc = _random_case(rng, law)
            q_w = s[2] - s[5]
            if on_manifold:
                x = list(x)
                x[I("q_w_ref_rad_s")], x[I("p_ref_rad_s")] = q_w, s[1]
                x = tuple(x)
            out, xd = law.step(s, x, gc, pc)
            w1, w2 = out[O("w1_rad_s2")], out[O("w2_rad_s2")]
            w1i = w1 + k * (x[I("q_w_ref_rad_s")] - q_w)
            w2i = w2 + k * (x[I("p_ref_rad_s")] - s[1])
            de_dot, da = eq21((q_w, s[2], s[1], s[0], 0.0), (w1i, w2i))
            assert xd[I("elevator_int_rad")] == pytest.approx(de_dot, rel=1e-12, abs=1e-12)
            assert out[1] - TRIM.aileron_rad == pytest.approx(da, rel=1e-12, abs=1e-12)


def test_lift_model_alpha_dot_is_a1b_plus_the_complementary_correction():
    cfg = HostConfig(limits=False, autothrottle=False, guard=None, alpha_dot="blend", alpha_blend_tau_s=0.25)
    law = HostAutopilot(D, TRIM, OPEN, cfg)
    c = law.constants
    rng = np.random.default_rng(7)
    for _ in range(100):
        s, x, gc, pc = _random_case(rng, law)
        _, xd = law.step(s, x, gc, pc)
        de = x[I("elevator_int_rad")] + law.k_q_s * s[2]
        a1b = alpha_dot_a1b(s[2], s[4] - TRIM.alpha_rad, s[0], de - TRIM.elevator_rad, c.Z_alpha, c.Z_de,
                            c.g_over_V)
        want = a1b + (s[4] - x[I("alpha_filt_rad")]) / 0.25
        assert xd[I("alpha_filt_rad")] == pytest.approx(want, rel=1e-12, abs=1e-14)


def test_zero_g_guard_barrier_holds_whenever_it_acts():
    """n_ddot = w3 - (g/V)(w2 sin(phi) + p^2 cos(phi)) >= -omega^2 (n - n_min) - 2 omega n_dot with
    n_dot = w1 - (g/V) p sin(phi) (ZeroGGuard's barrier), checked on the law's own outputs near zero g."""
    cfg = HostConfig(limits=False, autothrottle=False, alpha_dot="measured")
    law = HostAutopilot(D, TRIM, OPEN, cfg)
    g = cfg.guard
    gV = law.constants.g_over_V
    rng = np.random.default_rng(9)
    acted = 0
    for _ in range(400):
        s, x, gc, pc = _random_case(rng, law)
        s = list(s)
        s[5] = s[2] - rng.uniform(0.2, 1.5) * gV  # q_w between 0.2 and 1.5 g/V: near the guard's floor
        x = list(x)
        x[I("w1_rad_s2")] = rng.normal(0.0, 0.2)
        out, _ = law.step(tuple(s), tuple(x), gc - 0.3, pc)
        if not out[O("guard_active")]:
            continue
        acted += 1
        phi, p, q_w = s[0], s[1], s[2] - s[5]
        w1, w2, w3 = out[O("w1_rad_s2")], out[O("w2_rad_s2")], out[O("w3_rad_s3")]
        n = q_w + gV * math.cos(phi)
        n_dot = w1 - gV * p * math.sin(phi)
        n_ddot = w3 - gV * (w2 * math.sin(phi) + p * p * math.cos(phi))
        om = g.omega_rad_s
        assert n_ddot >= -om * om * (n - g.n_min_g * gV) - 2 * om * n_dot - 1e-9
    assert acted > 20


@pytest.mark.parametrize("rudder", ["auto", "beta-hold"])
def test_scheduled_direct_law_equals_the_fixed_one_on_a_flat_schedule(rudder):
    """Two grid points with the same derivatives: the scheduled law is the fixed law (to rounding), with the same
    rudder form; before, the scheduled law's beta-hold rudder was 0."""
    from autopilot.laws.direct.law import DirectAutopilot, ScheduledDirectAutopilot
    from autopilot.laws.interface import Snapshot

    d = Derivatives.load(MODELS / "c172p" / "derivatives.toml")
    fixed = DirectAutopilot(d, rudder=rudder)
    sched = ScheduledDirectAutopilot(d, [(1000.0, d), (9000.0, d)], rudder=rudder)
    rng = np.random.default_rng(2)
    for _ in range(100):
        snap = Snapshot(q_w_rad_s=float(rng.uniform(0.05, 0.2)), q_rad_s=float(rng.normal(0, 0.05)),
                        p_rad_s=float(rng.normal(0, 0.2)), r_rad_s=float(rng.normal(0, 0.05)),
                        phi_rad=float(rng.uniform(-0.7, 0.7)), beta_rad=float(rng.normal(0, 0.01)),
                        gamma_rad=float(rng.normal(0, 0.05)), psi_rad=float(rng.normal(0, 1.0)))
        x = tuple(float(v) for v in rng.normal(0, 0.05, 9))
        a = fixed.step(snap, x, 0.02, 0.5)
        b = sched.step_at(snap, x, 0.02, 0.5, 4000.0)
        assert (b.elevator_rad, b.aileron_rad, b.rudder_rad) == pytest.approx(
            (a.elevator_rad, a.aileron_rad, a.rudder_rad), rel=1e-9, abs=1e-12)
        assert b.state_dot == pytest.approx(a.state_dot, rel=1e-9, abs=1e-12)
    if rudder == "beta-hold":
        assert abs(a.rudder_rad) > 1e-6


# ------------------------------------------------------------------ track fade and bank protection (issue 12)
def test_track_fade_is_a_smooth_blend_into_the_roll_hold_with_the_bank_kept_in_its_margin():
    """s = smoothstep of the load factor between lo_g and hi_g (0 and 1 outside, continuous); below lo_g the roll
    command is the hold -2 zeta w e_dot - w^2 e about the level-turn bank at the reference psi rate
    (psi_dot = (g/V) tan(phi)); the barrier keeps e'' <= -om^2 (e - m) - 2 om e_dot (and its mirror)."""
    from autopilot.laws.common.track_fade import TrackFade

    f = TrackFade(bank_margin_deg=10.0)
    gV = 0.1
    big = 1e3
    assert f.roll_command(big, 0.7 * gV, gV, 0.0, 0.0, 0.0, 0.0)[1] == 1.0
    assert f.roll_command(0.0, 0.2 * gV, gV, 0.0, 0.0, 0.0, 0.0)[1] == 0.0
    assert f.roll_command(0.0, -0.45 * gV, gV, 0.0, 0.0, 0.0, 0.0)[1] == pytest.approx(0.5)
    eps = 1e-9
    for edge in (f.lo_g, f.hi_g):
        a = f.roll_command(0.0, (edge - eps) * gV, gV, 0.0, 0.0, 0.0, 0.0)[1]
        b = f.roll_command(0.0, (edge + eps) * gV, gV, 0.0, 0.0, 0.0, 0.0)[1]
        assert abs(a - b) < 1e-6
    rng = np.random.default_rng(12)
    m = math.radians(f.bank_margin_deg)
    for _ in range(500):
        psi_rate, psi_acc = rng.normal(0, 0.05), rng.normal(0, 0.02)
        phi_ref = math.atan(psi_rate / gV)
        phi_ref_rate = psi_acc / gV / (1.0 + (psi_rate / gV) ** 2)
        phi, p = phi_ref + rng.uniform(-1.2, 1.2) * m, rng.normal(0, 0.2)
        e, e_dot = phi - phi_ref, p - phi_ref_rate
        track = rng.normal(0, 2.0)
        n = rng.uniform(-0.2, 1.2) * gV
        cmd, s = f.roll_command(track, n, gV, p, phi, psi_rate, psi_acc)
        w = f.roll_omega_rad_s
        blended = s * track + (1.0 - s) * (-2.0 * f.roll_zeta * w * e_dot - w * w * e)
        om = f.bank_omega_rad_s
        hi = -om * om * (e - m) - 2 * om * e_dot
        lo = -om * om * (e + m) - 2 * om * e_dot
        expected = min(max(blended, lo), hi)
        assert cmd == pytest.approx(expected, rel=1e-12, abs=1e-12)
        if abs(n) < f.lo_g * gV:
            assert s == 0.0


def test_two_loop_track_fade_replaces_w2_and_keeps_gamma_third_derivative_through_eq24_d():
    """Near zero g the law's w2 is TrackFade's roll command on Eq. 29's w2 (the same law with the fade off), and
    gamma''' = f*_1 + D00 w2 + D01 w3 (the engine's Eq. 24 D) is what it was without the fade, to 1e-9; the psi
    integrator runs at s times its rate."""
    from autopilot.laws.paper.outer_loop import _eq24_analysis

    from autopilot.laws.common.track_fade import TrackFade

    cfg = HostConfig(limits=False, autothrottle=False, alpha_dot="measured", guard=None,
                     track_fade=TrackFade(bank_margin_deg=10.0))
    law = HostAutopilot(D, TRIM, OPEN, cfg)
    off = law.with_config(track_fade=None)
    fade = cfg.track_fade
    an = _eq24_analysis()
    row = sp.lambdify(list(an.system.states) + list(an.system.params), list(an.D.row(0)), "math")
    gV = law.constants.g_over_V
    rng = np.random.default_rng(3)
    changed = faded = 0
    for _ in range(400):
        s, x, gc, pc = _random_case(rng, law)
        s = list(s)
        s[5] = s[2] - rng.uniform(-0.2, 1.5) * gV + gV * math.cos(s[0])  # q_w: load factor -0.2 .. 1.5 g
        s, x = tuple(s), list(x)
        x[I("w1_rad_s2")] = rng.normal(0.0, 0.2)
        x = tuple(x)
        out, xd = law.step(s, x, gc, pc)
        ref, xr = off.step(s, x, gc, pc)
        phi, p, q_w = s[0], s[1], s[2] - s[5]
        n = q_w + gV * math.cos(phi)
        w2_exp, s_auth = fade.roll_command(ref[O("w2_rad_s2")], n, gV, p, phi, x[I("psi_ref_rate_rad_s")],
                                           x[I("psi_ref_acc_rad_s2")])
        assert out[O("w2_rad_s2")] == pytest.approx(w2_exp, rel=1e-12, abs=1e-12)
        d00, d01 = row(phi, p, q_w, x[I("w1_rad_s2")], s[8], s[9], gV)
        if abs(d01) > 0.1:
            g3 = d00 * out[O("w2_rad_s2")] + d01 * out[O("w3_rad_s3")]
            g3_ref = d00 * ref[O("w2_rad_s2")] + d01 * ref[O("w3_rad_s3")]
            assert g3 == pytest.approx(g3_ref, rel=1e-9, abs=1e-9)
        k = I("psi_dev_int_rad_s")
        assert xd[k] == pytest.approx(s_auth * xr[k], rel=1e-12, abs=1e-15)
        changed += out[O("w2_rad_s2")] != ref[O("w2_rad_s2")]
        faded += s_auth < 1.0
    assert changed > 50 and faded > 50


def test_direct_track_fade_replaces_the_roll_acceleration_and_keeps_gamma_third_derivative():
    """The direct law near zero g: the model's roll acceleration of the aileron (the direct system's p row,
    f_p + Lbar_da da) is TrackFade's roll command on the unfaded law's, and D00 de + D01 da (the engine's gamma row
    of D) is unchanged, to 1e-9; the psi integrator runs at s times its rate; the rudder is the law's for that
    aileron."""
    from autopilot.laws.common.incremental import _rows
    from autopilot.laws.direct.law import _analysis
    from autopilot.laws.direct.six_dof import DirectHostConfig, HostDirectAutopilot

    d = Derivatives.load(MODELS / "c172p" / "derivatives.toml")
    tc = TrimCommands(elevator_rad=-0.02, aileron_rad=0.001, rudder_rad=0.002, throttle_norm=0.6, vt_fps=d.V0_fps,
                      gamma_rad=0.0, psi_rad=0.3, alpha_rad=d.alpha0_rad)
    from autopilot.laws.common.track_fade import TrackFade

    cfg = DirectHostConfig(limits=False, autothrottle=False, speed_protection=None, det_floor_g=0.2,
                           track_fade=TrackFade(bank_margin_deg=10.0))
    law = HostDirectAutopilot(d, tc, OPEN, cfg)
    off = HostDirectAutopilot(d, tc, OPEN, replace(cfg, track_fade=None))
    fade = cfg.track_fade
    _fq, fp, params, _b = _rows()
    c = law.law.constants.as_dict()
    P = tuple(float(c[n]) for n in params)
    lda = float(c["Lbar_da"])
    an = _analysis()
    row = sp.lambdify(list(an.system.states) + list(an.system.params), list(an.D.row(0)), "math")
    gV = law.law.gV
    rng = np.random.default_rng(5)
    changed = faded = 0
    for _ in range(400):
        phi = float(rng.uniform(-0.8, 0.8))
        q = float(rng.normal(0, 0.05))
        load = float(rng.uniform(-0.2, 1.5))
        alpha_dot = q - (load * gV - gV * math.cos(phi))  # q_w = load g/V - (g/V) cos(phi)
        p = float(rng.normal(0, 0.3))
        s = (phi, p, q, float(rng.normal(0, 0.05)), d.alpha0_rad, alpha_dot, float(rng.normal(0, 0.01)), 0.0,
             float(rng.normal(0, 0.05)), 0.3 + float(rng.normal(0, 0.2)), d.V0_fps, 4000.0)
        x = list(law.initial_state())
        for i in range(9):
            x[i] += float(rng.normal(0, 0.05))
        x = tuple(x)
        out, xd = law.step(s, x, 0.0, 0.5)
        ref, xr = off.step(s, x, 0.0, 0.5)
        q_w = q - alpha_dot
        n = q_w + gV * math.cos(phi)
        # the law inverts with |n| floored at det_floor_g g/V (its q_w shifted to the floor, sign kept)
        floor = cfg.det_floor_g * gV
        q_w_law = q_w if abs(n) >= floor else math.copysign(floor, n) - gV * math.cos(phi)
        de, da = out[0] - tc.elevator_rad, out[1] - tc.aileron_rad
        de_r, da_r = ref[0] - tc.elevator_rad, ref[1] - tc.aileron_rad
        p_dot_ref = fp(q_w, q, p, phi, *P) + lda * da_r
        p_dot_exp, s_auth = fade.roll_command(p_dot_ref, n, gV, p, phi, x[5], x[6])
        assert fp(q_w, q, p, phi, *P) + lda * da == pytest.approx(p_dot_exp, rel=1e-9, abs=1e-9)
        d00, d01 = row(q_w_law, q, p, phi, s[8], s[9], *(float(c[sym.name]) for sym in an.system.params))
        assert d00 * de + d01 * da == pytest.approx(d00 * de_r + d01 * da_r, rel=1e-9, abs=1e-9)
        # the track integrator: held where the roll hold or the bank protection's barrier flies instead of the
        # track channel (the roll command changed: no wind-up), else at s times its rate
        held = p_dot_exp != p_dot_ref
        assert xd[7] == pytest.approx(0.0 if held else s_auth * xr[7], rel=1e-12, abs=1e-15)
        # the rudder compensates the yawing moment of the aileron that flies
        assert out[2] - tc.rudder_rad == pytest.approx(law.law.rudder_at(s[6], p, s[3], phi, da, x[8])[0],
                                                       rel=1e-12, abs=1e-15)
        changed += da != da_r
        faded += s_auth < 1.0
    assert changed > 50 and faded > 50
