"""Stability margins of the closed loop at trim (``autopilot margins``, issue 13).

* :mod:`~autopilot.margins.loop`: the loop at trim, discrete at the controller frame as the host and JSBSim step
  it (JSBSim's linearized airframe with the snapshot the law reads, the law's Jacobian);
* :mod:`~autopilot.margins.analysis`: one-loop-at-a-time and simultaneous margins with python-control;
* :mod:`~autopilot.margins.verify`: the margins checked by flight (added delay, scaled actuator gain);
* :mod:`~autopilot.margins.run`: a condition, a grid, the fleet, and their records;
* :mod:`~autopilot.margins.plots`: Bode, Nichols, margin map.
"""
