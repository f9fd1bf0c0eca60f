"""The direct law (Z_de out of the inversion): Theorem 1 on the ideal model, exact identities, the law's closed loop
on the ideal aircraft, and the zero-sideslip rudder for Y_dr = 0."""

from __future__ import annotations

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
