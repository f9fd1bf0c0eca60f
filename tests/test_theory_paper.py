"""The engine reproduces the paper's own derivations exactly (Eqs. 18-21 and 23-31, errata applied)."""

import numpy as np
import pytest
import sympy as sp

from autopilot.errors import NotDecouplableError
from autopilot.models import ideal_aircraft as ia
from autopilot.models.ideal_aircraft import (
    Lbar_da, Lbar_p, Lbar_phi, Mbar_de, Mbar_phi, Mbar_q, Mbar_qw, Z_alpha, Z_de, delta_e, g_over_V as gV,
    gamma, p, phi, psi, q, q_w, w1,
)


_S, _C = sp.symbols("S_phi C_phi")


def _zero(expr) -> bool:
    """Exact: expand the trig functions of phi, write sin/cos as S, C and reduce the numerator modulo S^2 + C^2 - 1.

    A polynomial identity check (no heuristic simplification, so it is fast and cannot be fooled by sympy's
    simplify giving up).
    """
    e = sp.expand_trig(sp.sympify(expr)).xreplace({sp.sin(phi): _S, sp.cos(phi): _C})
    assert not e.has(sp.sin, sp.cos), e
    num = sp.numer(sp.together(e))
    _, rem = sp.reduced(sp.expand(num), [_S ** 2 + _C ** 2 - 1], _S, _C)
    return sp.expand(rem) == 0


def _matrix_equal(a, b) -> bool:
    a, b = sp.Matrix(a), sp.Matrix(b)
    return a.shape == b.shape and all(_zero(x - y) for x, y in zip(a, b))


@pytest.fixture(scope="module")
def inner():
    return ia.inner_loop_system().decoupling()


@pytest.fixture(scope="module")
def outer():
    return ia.outer_loop_system(extended=True).decoupling()


# ---------------------------------------------------------------- inner loop, Eqs. 18-22
def test_inner_loop_relative_degrees_D_and_f_star(inner):
    assert inner.relative_degrees == (0, 1)
    assert _matrix_equal(inner.D, [[-Z_de, 0], [0, Lbar_da]])
    eq20 = [Z_alpha * (q - q_w) + gV * p * sp.sin(phi), Lbar_p * p + Lbar_phi * sp.sin(phi)]
    assert _matrix_equal(inner.f_star, eq20)
    assert inner.singular_set.empty


def test_inner_loop_A1_matches_paper(inner):
    A1 = [[-Z_alpha, Z_alpha, gV * sp.sin(phi), gV * p * sp.cos(phi), 0],
          [Mbar_qw, Mbar_q, 0, -Mbar_phi * sp.sin(phi), Mbar_de],
          [0, 0, Lbar_p, Lbar_phi * sp.cos(phi), 0],
          [0, 0, 1, 0, 0],
          [0, 0, 0, 0, 0]]
    assert _matrix_equal(inner.A(1), A1)
    assert inner.A(0) == sp.eye(5)


def test_inner_loop_law_is_eq21(inner):
    law = inner.control_law()  # K = 0, Lambda = I: Eq. 7
    v1, v2 = law.commands
    eq21 = [(Z_alpha * (q - q_w) + gV * p * sp.sin(phi) - v1) / Z_de,
            -(Lbar_p * p + Lbar_phi * sp.sin(phi) - v2) / Lbar_da]
    assert _matrix_equal(law.expr, eq21)


def test_inner_loop_closed_loop_is_eq22(inner):
    sysm = inner.system
    law = inner.control_law()
    closed = (sysm.f + sysm.B * law.expr)
    v1, v2 = law.commands
    assert _zero(closed[0] - v1)          # q_w_dot = w1
    assert _zero(closed[2] - v2)          # p_dot = w2
    assert _zero(closed[4] - (Z_alpha * (q - q_w) + gV * p * sp.sin(phi) - v1) / Z_de)


# ---------------------------------------------------------------- outer loop, Eqs. 23-31
def test_eq23_is_not_decouplable_and_names_the_rows():
    with pytest.raises(NotDecouplableError) as exc:
        ia.outer_loop_system(extended=False).decoupling()
    msg = str(exc.value)
    assert "gamma" in msg and "psi" in msg and "dynamic extension" in msg
    assert "w2" in msg  # the column of D that is zero


def test_eq24_state_order_and_inputs():
    s = ia.outer_loop_system(extended=True)
    assert [x.name for x in s.states] == ["phi", "p", "q_w", "w1", "gamma", "psi"]
    assert [u.name for u in s.inputs] == ["w2", "w3"]


def _aux():
    xi = q_w * sp.sin(phi) + gV * sp.sin(2 * phi)
    zeta = q_w * sp.cos(phi) + gV * sp.cos(2 * phi)
    mu = (q_w * sp.cos(phi) + 2 * gV * sp.cos(2 * phi)) * p + w1 * sp.sin(phi)
    nu = -(q_w * sp.sin(phi) + 2 * gV * sp.sin(2 * phi)) * p + w1 * sp.cos(phi)
    return xi, zeta, mu, nu


def test_eq25_CA1_CA2(outer):
    xi, zeta, mu, nu = _aux()
    C = outer.system.C
    CA1 = [[-xi, 0, sp.cos(phi), 0, 0, 0], [zeta, 0, sp.sin(phi), 0, 0, 0]]
    CA2 = [[-mu, -xi, -p * sp.sin(phi), sp.cos(phi), 0, 0], [nu, zeta, p * sp.cos(phi), sp.sin(phi), 0, 0]]
    assert _matrix_equal(C * outer.A(1), CA1)
    assert _matrix_equal(C * outer.A(2), CA2)


def test_eq27_D_f_star_and_det(outer):
    xi, zeta, mu, nu = _aux()
    assert outer.relative_degrees == (2, 2)
    assert not outer.has_zero_dynamics
    assert _matrix_equal(outer.D, [[-xi, sp.cos(phi)], [zeta, sp.sin(phi)]])
    assert _matrix_equal(outer.f_star, [-mu * p - p * w1 * sp.sin(phi), nu * p + p * w1 * sp.cos(phi)])
    assert sp.simplify(outer.det_D - (-(q_w + gV * sp.cos(phi)))) == 0
    assert len(outer.singular_set.factors) == 1
    assert sp.simplify(outer.singular_set.factors[0] - (q_w + gV * sp.cos(phi))) in (0,) or \
        sp.simplify(outer.singular_set.factors[0] + (q_w + gV * sp.cos(phi))) == 0
    assert "q_w" in str(outer.singular_set) and "cos(phi)" in str(outer.singular_set)


def test_eq30_second_derivatives(outer):
    xi, zeta, _, _ = _aux()
    chain_g, chain_p = outer.chains
    assert _zero(chain_g[1] - ia.gamma_dot_expr())
    assert _zero(chain_g[2] - (-xi * p + w1 * sp.cos(phi)))
    assert _zero(chain_p[2] - (zeta * p + w1 * sp.sin(phi)))


def test_eq29_law_with_eq28_gains(outer):
    a1, b1, c1, a2, b2, c2 = sp.symbols("a1 b1 c1 a2 b2 c2")
    K = [[-a1, -b1, -c1], [-a2, -b2, -c2]]
    law = outer.control_law(K=K, Lambda=[a1, a2])
    gc, pc = law.commands
    xi, zeta, mu, nu = _aux()
    g1, g2 = ia.gamma_dot_expr(), -xi * p + w1 * sp.cos(phi)
    s1, s2 = ia.psi_dot_expr(), zeta * p + w1 * sp.sin(phi)
    det = -(q_w + gV * sp.cos(phi))
    vec = sp.Matrix([-(a1 * gamma + b1 * g1 + c1 * g2 - a1 * gc) + mu * p + p * w1 * sp.sin(phi),
                     -(a2 * psi + b2 * s1 + c2 * s2 - a2 * pc) - nu * p - p * w1 * sp.cos(phi)])
    eq29 = sp.Matrix([[sp.sin(phi), -sp.cos(phi)], [-zeta, -xi]]) * vec / det
    assert _matrix_equal(law.expr, eq29)


def test_eq31_closed_loop_outputs(outer):
    """Substituting Eq. 29 into Eq. 24: gamma''' + c1 gamma'' + b1 gamma' + a1 (gamma - gamma_c) = 0."""
    law = outer.control_law(poles=[[-1.0, -1.5, -2.0], [-0.5, -1.0, -3.0]])
    sysm = outer.system
    closed = sysm.f + sysm.B * law.expr
    x = sp.Matrix(sysm.states)
    for i, gains in enumerate(law.gains):
        chain = outer.chains[i]
        third = (sp.Matrix([chain[2]]).jacobian(x) * closed)[0]
        c0, c1_, c2_ = gains.coefficients
        residual = third + c2_ * chain[2] + c1_ * chain[1] + c0 * (chain[0] - law.commands[i])
        # evaluate at random points (the expression is large; exact simplification is covered by Eq. 29 above)
        rng = np.random.default_rng(i)
        for _ in range(5):
            vals = {s: rng.uniform(-0.6, 0.6) for s in sysm.states}
            vals.update({c: rng.uniform(-0.5, 0.5) for c in law.commands})
            vals[gV] = 0.05
            assert abs(float(residual.xreplace(vals))) < 1e-9


# ---------------------------------------------------------------- zero dynamics of Eq. 18
@pytest.mark.parametrize("Z_de_value, verdict", [(-0.2, "unstable"), (0.2, "stable")])
def test_inner_loop_zero_dynamics(inner, Z_de_value, verdict):
    params = dict(Z_alpha=1.5, Z_de=Z_de_value, Mbar_q=-1.5, Mbar_qw=3.0, Mbar_phi=0.2, Mbar_de=-10.0,
                  Lbar_p=-3.0, Lbar_phi=0.05, Lbar_da=20.0, g_over_V=0.05)
    zd = inner.zero_dynamics({s.name: 0.0 for s in inner.system.states}, u0=[0.0, 0.0], params=params)
    expected = np.roots([1.0, -params["Mbar_q"], -params["Mbar_de"] * params["Z_alpha"] / params["Z_de"]])
    assert np.allclose(np.sort_complex(zd.eigenvalues), np.sort_complex(expected), atol=1e-9)
    assert zd.verdict == verdict


def test_outer_loop_has_no_zero_dynamics(outer):
    zd = outer.zero_dynamics([0.0] * 6, params={"g_over_V": 0.05})
    assert zd.verdict == "none" and zd.eigenvalues.size == 0


def test_zero_dynamics_rejects_non_equilibrium(inner):
    params = dict(Z_alpha=1.5, Z_de=0.2, Mbar_q=-1.5, Mbar_qw=3.0, Mbar_phi=0.2, Mbar_de=-10.0,
                  Lbar_p=-3.0, Lbar_phi=0.05, Lbar_da=20.0, g_over_V=0.05)
    with pytest.raises(ValueError, match="not an equilibrium"):
        inner.zero_dynamics([0.0, 0.0, 0.0, 0.0, 0.1], params=params)  # delta_e = 0.1 pitches the aircraft


def test_the_exact_checker_can_fail():
    assert _zero(sp.sin(2 * phi) - 2 * sp.sin(phi) * sp.cos(phi))
    assert not _zero(sp.sin(2 * phi) - sp.sin(phi))
    assert not _matrix_equal([[sp.cos(phi), 0]], [[sp.sin(phi), 0]])
    # the errata's lost leading minus of nu (Eq. 26b) would be caught
    _, _, _, nu = _aux()
    assert not _zero(nu - ((q_w * sp.sin(phi) + 2 * gV * sp.sin(2 * phi)) * p + w1 * sp.cos(phi)))
