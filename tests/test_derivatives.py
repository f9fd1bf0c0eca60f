"""The derivative record: A6/A7 constants derived again from Eqs. A1-A5 with sympy, file validation, conventions."""

import math

import pytest
import sympy as sp

from autopilot.conventions import load_factor, wrap_pi
from autopilot.errors import UserInputError
from autopilot.models.derivatives import Derivatives

VALUES = dict(Z_alpha=1.2, Z_de=0.07, M_q=1.1, M_alpha=9.0, M_alphadot=0.3, M_de=-15.0, Y_beta=0.25, Y_p=0.01,
              Y_r=-0.02, Y_dr=0.04, L_beta=-20.0, L_p=-3.2, L_r=0.6, L_da=-25.0, L_dr=4.0, N_beta=6.0, N_p=-0.05,
              N_r=-0.5, N_da=-1.0, N_dr=-3.0, alpha0_rad=0.03, V0_fps=700.0, L_rdot=0.02)


def test_A7_matches_elimination_of_alpha():
    """Solve A1b (with A3a: alpha_dot = q - q_w) for alpha, substitute into A1d, read off the barred constants."""
    q, q_w, phi, de, alpha = sp.symbols("q q_w phi de alpha")
    d = Derivatives(**VALUES)
    gV = d.g_over_V
    alpha_sol = sp.solve(sp.Eq(q - q_w, q - d.Z_alpha * alpha - gV * (1 - sp.cos(phi)) + d.Z_de * de), alpha)[0]
    q_dot = sp.expand(-d.M_q * q - d.M_alpha * alpha_sol - d.M_alphadot * (q - q_w) + d.M_de * de)
    c = d.ideal(rudder="A4")
    assert float(q_dot.coeff(q)) == pytest.approx(c.Mbar_q, rel=1e-12)
    assert float(q_dot.coeff(q_w)) == pytest.approx(c.Mbar_qw, rel=1e-12)
    assert float(q_dot.coeff(de)) == pytest.approx(c.Mbar_de, rel=1e-12)
    assert float(q_dot.coeff(sp.cos(phi))) == pytest.approx(c.Mbar_phi, rel=1e-12)  # Mbar_phi (cos(phi) - 1)


def test_A6_matches_rudder_law_A4_on_the_zero_sideslip_manifold():
    """A4 cancels the bracket of A1a; with beta = 0 then r = alpha0 p + (g/V0) sin(phi) (A5); A1c gives A6."""
    p, phi, da, rdot = sp.symbols("p phi da rdot")
    d = Derivatives(**VALUES)
    gV = d.g_over_V
    r = d.alpha0_rad * p + gV * sp.sin(phi)
    dr = (d.Y_p * p + d.Y_r * r) / d.Y_dr                      # A4 with beta = 0
    r_dot = d.N_r * r + d.N_p * p + d.N_dr * dr + d.N_da * da   # A1e, p_dot term dropped as in A6
    p_dot = sp.expand(d.L_p * p + d.L_r * r + d.L_da * da + d.L_rdot * r_dot + d.L_dr * dr)
    c = d.ideal(rudder="A4")
    assert float(p_dot.coeff(p)) == pytest.approx(c.Lbar_p, rel=1e-12)
    assert float(p_dot.coeff(sp.sin(phi))) == pytest.approx(c.Lbar_phi, rel=1e-12)
    assert float(p_dot.coeff(da)) == pytest.approx(c.Lbar_da, rel=1e-12)


def test_yaw_moment_form_where_Y_dr_is_zero():
    d = Derivatives(**{**VALUES, "Y_dr": 0.0, "L_rdot": 0.0})
    with pytest.raises(UserInputError, match="Y_dr"):
        d.ideal(rudder="A4")
    c = d.ideal(rudder="auto")
    assert c.rudder_form == "yaw-moment"
    # with L_dr = 0 the form reduces to L_p + a L_r and b L_r
    d0 = Derivatives(**{**VALUES, "Y_dr": 0.0, "L_rdot": 0.0, "L_dr": 0.0})
    c0 = d0.ideal()
    a = (d0.alpha0_rad - d0.Y_p) / (1 + d0.Y_r)
    b = d0.g_over_V / (1 + d0.Y_r)
    assert c0.Lbar_p == pytest.approx(d0.L_p + a * d0.L_r)
    assert c0.Lbar_phi == pytest.approx(b * d0.L_r)
    assert c0.Lbar_da == pytest.approx(d0.L_da)


def test_from_mapping_names_bad_items(tmp_path):
    with pytest.raises(UserInputError, match="unknown derivative 'Z_alfa'"):
        Derivatives.from_mapping({**VALUES, "Z_alfa": 1.0})
    missing = dict(VALUES)
    del missing["L_p"]
    with pytest.raises(UserInputError, match="missing derivative 'L_p'"):
        Derivatives.from_mapping(missing)
    with pytest.raises(UserInputError, match="'N_r' = 'x' is not a finite number"):
        Derivatives.from_mapping({**VALUES, "N_r": "x"})
    with pytest.raises(UserInputError, match="V0_fps"):
        Derivatives.from_mapping({**VALUES, "V0_fps": -1.0})
    bad = tmp_path / "d.toml"
    bad.write_text("Z_alpha = [")
    with pytest.raises(UserInputError, match="not valid TOML"):
        Derivatives.load(bad)
    with pytest.raises(UserInputError, match="does not exist"):
        Derivatives.load(tmp_path / "none.toml")


def test_scaled_offsets_every_named_field():
    d = Derivatives(**VALUES)
    s = d.scaled({"Z_alpha": 1.1, "L_p": 0.9})
    assert s.Z_alpha == pytest.approx(1.32) and s.L_p == pytest.approx(-2.88) and s.N_r == d.N_r
    with pytest.raises(UserInputError, match="unknown derivative 'foo'"):
        d.scaled({"foo": 1.1})


def test_wrap_pi_and_load_factor():
    assert wrap_pi(math.radians(350.0)) == pytest.approx(math.radians(-10.0))
    assert wrap_pi(math.pi) == pytest.approx(-math.pi)
    assert wrap_pi(-math.radians(190.0)) == pytest.approx(math.radians(170.0))
    assert load_factor(0.0, 0.0, 700.0) == pytest.approx(1.0)
    # a level 60-deg-bank turn pulls 2 g: q_w = (g/V) tan(phi) sin(phi)... n = cos(phi) + V q_w / g = 1/cos(phi)
    phi = math.radians(60.0)
    q_w = 32.174 / 700.0 * math.sin(phi) * math.tan(phi)
    assert load_factor(q_w, phi, 700.0) == pytest.approx(2.0, rel=1e-9)


def test_rough_tas_is_the_standard_atmospheres_density_ratio():
    """``rough_tas_fps`` = V_c / sqrt(sigma): at sea level TAS = CAS; at 10000 ft the ISA density ratio is 0.73848
    (ICAO table), so TAS/CAS = 1.1637 (to 1e-4, the fit's accuracy); held at the tropopause (36089 ft) above it."""
    from autopilot.conventions import KT_TO_FPS, rough_tas_fps

    assert rough_tas_fps(0.0, 100.0) == 100.0 * KT_TO_FPS
    assert rough_tas_fps(10000.0, 100.0) / (100.0 * KT_TO_FPS) == pytest.approx(0.73848 ** -0.5, abs=1e-4)
    assert rough_tas_fps(45000.0, 250.0) == rough_tas_fps(36089.0, 250.0)
