"""Properties of the decoupling engine on systems other than the paper's (linear, random nonlinear, bad input)."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.signal
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from autopilot.errors import NotDecouplableError
from autopilot.theory import NonlinearSystem, gains_from_poles, relative_degrees

SETTINGS = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


# ---------------------------------------------------------------- linear special case (Falb-Wolovich)
@st.composite
def linear_systems(draw):
    n = draw(st.integers(2, 4))
    m = draw(st.integers(1, min(2, n)))
    ints = st.integers(-2, 2)
    A = sp.Matrix(n, n, [draw(ints) for _ in range(n * n)])
    B = sp.Matrix(n, m, [draw(ints) for _ in range(n * m)])
    C = sp.Matrix(m, n, [draw(ints) for _ in range(m * n)])
    return A, B, C


@SETTINGS
@given(linear_systems())
def test_linear_case_matches_falb_wolovich(sysdata):
    A, B, C = sysdata
    n, m = B.shape
    x = sp.symbols(f"x0:{n}")
    u = sp.symbols(f"u0:{m}")
    sysm = NonlinearSystem(x, u, A * sp.Matrix(x), B, C)
    from autopilot.theory.decoupling import DecouplingAnalysis
    an = DecouplingAnalysis(sysm, require_decouplable=False)
    for j in range(n):
        assert an.A(j) == A ** j  # Eq. 3 reduces to A_j = A^j
    for i in range(m):
        expected = next((j for j in range(n) if any(e != 0 for e in C.row(i) * A ** j * B)), None)
        assert an.relative_degrees[i] == expected
    if all(d is not None for d in an.relative_degrees):
        D_fw = sp.Matrix.vstack(*[C.row(i) * A ** d * B for i, d in enumerate(an.relative_degrees)])
        assert an.D == D_fw


def test_output_never_reached_is_reported_not_looped():
    x1, x2, u = sp.symbols("x1 x2 u")
    sysm = NonlinearSystem([x1, x2], [u], [-x1, x2], [[0], [1]], [x1], name="unreachable")
    assert relative_degrees(sysm) == (None,)
    with pytest.raises(NotDecouplableError, match="x1"):
        sysm.decoupling()


# ---------------------------------------------------------------- random decouplable nonlinear systems
@st.composite
def nonlinear_systems(draw):
    """Relative degrees (1, 0) with one stable internal state; D(x) nonsingular for every x by construction."""
    c = st.floats(-0.5, 0.5)
    a1, a2, a3, a4, a5, c1, c2, b2 = (draw(c) for _ in range(8))
    b1 = draw(st.floats(0.0, 0.5))
    x1, x2, x3, x4 = sp.symbols("x1 x2 x3 x4")
    u1, u2 = sp.symbols("u1 u2")
    f = [x2 + a1 * sp.sin(x4), a2 * sp.sin(x1) + a3 * x2 * x4, a4 * x1 * x2, -x4 + a5 * x1 * x3]
    B = [[0, 0], [1 + b1 * x1 ** 2, c1], [c2, 1 + b2 * sp.cos(x2)], [0, 0]]
    sysm = NonlinearSystem([x1, x2, x3, x4], [u1, u2], f, B, [x1, x3], name="random")
    return sysm, a1


@SETTINGS
@given(nonlinear_systems(), st.lists(st.floats(-1, 1), min_size=6, max_size=6))
def test_compiled_law_gives_y_to_the_1_plus_d_equal_v(data, point):
    sysm, a1 = data
    an = sysm.decoupling()
    assert an.relative_degrees == (1, 0)
    fast = an.control_law().bind()
    x, v = point[:4], point[4:]
    u = np.array(fast(x, v))
    fn = sp.lambdify([sysm.states], list(sysm.f), "math")
    Bn = sp.lambdify([sysm.states], sysm.B.tolist(), "math")
    xdot = np.array(fn(x)) + np.array(Bn(x), dtype=float) @ u
    # y1 = x1: y1'' = d/dt (x2 + a1 sin x4) (hand-derived, independent of the engine's chain)
    y1_dd = xdot[1] + a1 * math.cos(x[3]) * xdot[3]
    y2_d = xdot[2]
    assert abs(y1_dd - v[0]) < 1e-6
    assert abs(y2_d - v[1]) < 1e-6


@SETTINGS
@given(nonlinear_systems())
def test_pole_placed_outputs_follow_their_own_eq15_response(data):
    sysm, _ = data
    an = sysm.decoupling()
    poles1, poles2 = [-1.0, -2.5], [-1.5]
    law = an.control_law(poles=[poles1, poles2])
    fast = law.bind()
    fn = sp.lambdify([sysm.states], list(sysm.f), "math")
    Bn = sp.lambdify([sysm.states], sysm.B.tolist(), "math")

    def rhs(t, x):
        u = np.array(fast(x, (1.0, 0.0)))
        return np.array(fn(x)) + np.array(Bn(x), dtype=float) @ u

    t = np.linspace(0.0, 4.0, 81)
    sol = scipy.integrate.solve_ivp(rhs, (0.0, 4.0), np.zeros(4), t_eval=t, method="DOP853", rtol=1e-11, atol=1e-13)
    assert sol.success
    g = law.gains[0]
    den = [1.0] + list(g.coefficients[::-1])
    _, y_ref = scipy.signal.step(scipy.signal.lti([g.lam], den), T=t)
    assert np.max(np.abs(sol.y[0] - y_ref)) < 1e-6     # own response (Eq. 15)
    assert np.max(np.abs(sol.y[2])) < 1e-8             # response to the other command


def test_gains_from_poles_place_the_poles():
    g = gains_from_poles([-1.0, complex(-2, 3), complex(-2, -3)])
    poly = [1.0] + list(g.coefficients[::-1])
    assert np.allclose(np.sort_complex(np.roots(poly)), np.sort_complex([-1, -2 + 3j, -2 - 3j]))
    assert g.lam == pytest.approx(g.coefficients[0])
    with pytest.raises(ValueError, match="conjugate"):
        gains_from_poles([complex(-1, 1), -2.0])
    with pytest.raises(ValueError, match="origin"):
        gains_from_poles([0.0, -1.0])


def test_closed_loop_linearization_has_the_chosen_poles():
    """Linear system through the nonlinear engine: closed-loop eigenvalues = chosen poles (+ zero dynamics)."""
    A = sp.Matrix([[0, 1, 0], [-2, -1, 1], [0, 0, -3]])
    B = sp.Matrix([[0], [1], [1]])
    x = sp.symbols("x0:3")
    u = sp.symbols("u0")
    sysm = NonlinearSystem(x, [u], A * sp.Matrix(x), B, [[1, 0, 0]])
    an = sysm.decoupling()
    law = an.control_law(poles=[[-4.0, -5.0]])
    closed = sysm.f + sysm.B * law.expr
    Acl = np.array(closed.jacobian(sp.Matrix(x)).evalf(), dtype=float)
    zd = an.zero_dynamics([0, 0, 0])
    eig = np.sort_complex(np.linalg.eigvals(Acl))
    assert np.allclose(eig, np.sort_complex(np.r_[-4.0, -5.0, zd.eigenvalues]), atol=1e-9)


# ---------------------------------------------------------------- dynamic extension
def test_dynamic_extension_moves_input_into_state():
    x, u, w = sp.symbols("x u w")
    sysm = NonlinearSystem([x], [u], [sp.sin(x)], [[2]], [x])
    ext = sysm.dynamic_extension({u: w})
    assert ext.states == (x, u) and ext.inputs == (w,)
    assert ext.f == sp.Matrix([sp.sin(x) + 2 * u, 0]) and ext.B == sp.Matrix([[0], [1]])
    assert ext.decoupling().relative_degrees == (1,)
    with pytest.raises(ValueError, match="not an input"):
        sysm.dynamic_extension({x: w})


# ---------------------------------------------------------------- bad input
def test_bad_input_errors_name_the_item():
    x1, x2, u1, u2, k = sp.symbols("x1 x2 u1 u2 k")
    with pytest.raises(ValueError, match="not affine.*u1"):
        NonlinearSystem.from_equations([x1, x2], [u1], [x2, u1 ** 2], [x1])
    with pytest.raises(ValueError, match="not affine.*u1"):
        NonlinearSystem([x1, x2], [u1], [x2, u1], [[0], [1]], [x1])
    with pytest.raises(ValueError, match=r"B has shape \(2, 1\), expected \(2, 2\)"):
        NonlinearSystem([x1, x2], [u1, u2], [x2, 0], [[0], [1]], [x1])
    with pytest.raises(ValueError, match="f has shape"):
        NonlinearSystem([x1, x2], [u1], [x2, 0, 1], [[0], [1]], [x1])
    with pytest.raises(ValueError, match="C has 3 columns, expected 2"):
        NonlinearSystem([x1, x2], [u1], [x2, 0], [[0], [1]], [[1, 0, 0]])
    with pytest.raises(ValueError, match="'k'.*neither a state nor a declared parameter"):
        NonlinearSystem([x1, x2], [u1], [x2, -k * x1], [[0], [1]], [x1])
    sysm = NonlinearSystem([x1, x2], [u1], [x2, -k * x1], [[0], [1]], [x1], params=[k])
    law = sysm.decoupling().control_law(poles=[[-1, -2]])
    with pytest.raises(ValueError, match="parameter 'k' has no value"):
        law.bind({})
    with pytest.raises(ValueError, match="unknown parameter 'kk'"):
        law.bind({"k": 1.0, "kk": 2.0})
    with pytest.raises(ValueError, match="poles for output 'x1': 3 given"):
        sysm.decoupling().control_law(poles=[[-1, -2, -3]])
    ok = law.bind({"k": 1.0})
    assert len(ok((0.1, 0.2), (0.0,))) == 1


def test_is_zero_probe_then_simplify():
    from autopilot.theory.decoupling import is_zero
    x, y = sp.symbols("x y")
    assert is_zero(sp.sin(x) ** 2 + sp.cos(x) ** 2 - 1)          # identically zero: decided by simplify
    assert is_zero(sp.sin(2 * x) - 2 * sp.sin(x) * sp.cos(x))
    assert not is_zero(x * y - 0.3)                                # nonzero at a probe
    assert not is_zero(1e-300 * sp.cos(x))                         # tiny but not identically zero
