"""Run folders: logs and summaries (:mod:`~autopilot.output.logs`) and plots (:mod:`~autopilot.output.plots`)."""
