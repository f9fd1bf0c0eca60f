"""Does the same turbulence seed give the same gusts along a different path? JSBSim's model against ours.

For each aircraft and flight file (a turn and a climb) and each turbulence source (JSBSim's milspec and tustin
models seeded through ``atmosphere/randomseed``, and the host's seeded Dryden, :mod:`autopilot.models.turbulence`),
the flight and its straight twin (no commands) are flown with the same draw (moderate turbulence, no other
perturbation); printed: the largest difference between the two logged NED gust vectors, relative to the gust rms,
and the same flight flown twice (reproducibility). Run (about 30 s):
``nice -n 10 .venv/bin/python benchmarks/study_jsbsim_turbulence.py``.
"""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import tomli_w

from autopilot.campaign import flights as F
from autopilot.campaign.perturbations import draw
from autopilot.campaign.spec import load_campaign
from autopilot.host.gusts import GUST_OUTPUTS
from autopilot.host.jsbsim_adapter import quiet_stdout

ROOT = Path(__file__).resolve().parents[1]
FLIGHTS = {"c172p turn90": "runs/compare/c172p_turn90.toml", "c172p climb": "runs/c172p-climb.toml",
           "f16 turn90": "runs/turn90.toml", "f16 climb": "runs/climb.toml"}
SOURCES = (("jsbsim", "milspec"), ("jsbsim", "tustin"), ("host", "milspec"))


def gusts(spec, plan) -> np.ndarray:
    res, _ = F.fly_draw(spec, draw(spec, 0), plan, "decoupling")
    return res.log[list(GUST_OUTPUTS)].to_numpy()


def main() -> None:
    tmp = Path(tempfile.mkdtemp(prefix="study_turb_"))
    print(f"{'flight':14} {'source':15} {'rms fps':>8} {'twin max|dg| fps':>17} {'/ rms':>7} "
          f"{'repeat max|dg|':>15}")
    for name, path in FLIGHTS.items():
        for source, model in SOURCES:
            p = tmp / "s.toml"
            p.write_text(tomli_w.dumps({"name": "study", "flights": [str(ROOT / path)], "n_per_flight": 1,
                                        "seed": 11, "perturbations": {"turbulence": "moderate",
                                                                      "turbulence_model": model,
                                                                      "turbulence_source": source}}))
            spec = load_campaign(p)
            plan = F.plan_for(spec, draw(spec, 0))
            with quiet_stdout():
                a = gusts(spec, plan)
                b = gusts(spec, F.twin_plan(plan))
                c = gusts(spec, plan)
            n = min(len(a), len(b))
            rms = float(np.sqrt(np.mean(a ** 2)))
            d = float(np.max(np.abs(a[:n] - b[:n])))
            r = float(np.max(np.abs(a - c)))
            label = f"{source}/{model}" if source == "jsbsim" else "host Dryden"
            print(f"{name:14} {label:15} {rms:8.2f} {d:17.3f} {d / rms:7.3f} {r:15.3g}")


if __name__ == "__main__":
    main()
