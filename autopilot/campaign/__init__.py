"""Robustness campaigns: N flights of one or more flight files under seeded random perturbations.

Layout (one module per concept):

* :mod:`~autopilot.campaign.spec` - the campaign file (TOML) and its validation.
* :mod:`~autopilot.campaign.perturbations` - the seeded draw of one flight (derivative scale factors, turbulence,
  steady wind, sensor noise and delay, initial-condition spread); a pure function of (seed, flight index).
* :mod:`~autopilot.campaign.sensors` - the measurement chain (noise, delay) between the aircraft and a law.
* :mod:`~autopilot.campaign.flights` - one perturbed flight through the host (:mod:`autopilot.host.flight`): what a
  worker process runs; each worker builds and keeps its own FDM (``FGFDMExec`` is not picklable).
* :mod:`~autopilot.campaign.backends` - local worker processes (default) and Dask distributed.
* :mod:`~autopilot.campaign.runner` - the campaign: results appended to ``results.jsonl`` as they arrive,
  ``--resume``, the table, ``campaign.json`` and the histogram plot.
* :mod:`~autopilot.campaign.fleet` - ``autopilot fleet``: turn90 and climb on every fleet aircraft at its cruise
  through the same backends and runner, with the issue-10 targets and verdicts per aircraft.
"""
