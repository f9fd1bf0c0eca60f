"""Control laws of the paper's two-loop design (Fig. 1), each a pure function of a state snapshot.

* :mod:`~autopilot.laws.paper.inner_loop`: Eq. 21 (decouples q_w from phi) behind the elevator integrator, and the q
  feedback to the elevator the paper adds for damping.
* :mod:`~autopilot.laws.paper.outer_loop`: Eq. 29 (decouples gamma from psi) after the dynamic extension of w1 (Eq. 24),
  the gains a_i, b_i, c_i of Eq. 28 from chosen poles, and the zero-g guard.
* :mod:`~autopilot.laws.paper.alternative_outer`: the outer loop with ``phi_dot = w4`` and an approximate differentiator.
* :mod:`~autopilot.laws.paper.rudder`: Eq. A4 and the sideslip-hold rudder (Eq. 14 applied to y = beta).
* :mod:`~autopilot.laws.paper.two_loop`: the composition (Fig. 1) with its explicit controller state.
"""
