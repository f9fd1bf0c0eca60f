"""The plugin in JSBSim's own turbulence: the turbulence configuration it now engages there (what a campaign in
turbulence flies: the robust bases, the aircraft's [autopilot.turbulence] keys, the stall-based speed protection
with the trim's stall speed) against the calm law it flew before (``turbulence=False``), same seeds.

The user's session: the aircraft trimmed at its condition (the project's variant as a plain FGFDMExec), JSBSim's
MIL-F-8785C turbulence as a campaign sets it (``atmosphere/turb-type`` 3, severity and 20-ft wind of
:data:`autopilot.campaign.spec.TURBULENCE`), engaged at once; 10 s hold, then a 45-deg right turn at 3 deg/s, 40 s.

    python benchmarks/study_plugin_turbulence.py [--seeds 3] [--severity moderate]
"""

from __future__ import annotations

import argparse
import math
import statistics

import autopilot
from autopilot.campaign.spec import TURBULENCE, TURBULENCE_WIND_20FT_KT
from autopilot.conventions import KT_TO_FPS
from autopilot.host.jsbsim_adapter import FDM

CASES = (("c172p", 4000.0, 100.0), ("pa28", 5000.0, 105.0), ("A320", 30000.0, 300.0))


def flight(aircraft: str, h_ft: float, kcas: float, severity: str, seed: int, turbulence: bool | None) -> dict:
    fdm = FDM(aircraft).raw
    fdm["ic/h-sl-ft"], fdm["ic/vc-kts"], fdm["ic/gamma-deg"], fdm["ic/psi-true-deg"] = h_ft, kcas, 0.0, 0.0
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    fdm.do_trim(1)
    fdm["atmosphere/randomseed"] = float(seed)
    fdm["atmosphere/turb-type"] = 3.0
    fdm["atmosphere/turbulence/milspec/severity"] = float(TURBULENCE[severity])
    fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = TURBULENCE_WIND_20FT_KT[severity] * KT_TO_FPS
    ap = autopilot.attach(fdm, aircraft, turbulence=turbulence)
    assert ap.engage(), ap.status_reason
    hz = int(round(1.0 / fdm.get_delta_t()))
    for k in range(40 * hz):
        if k == 10 * hz:
            ap.command(psi_deg=45.0, rate_deg_s=3.0)
        ap.run()
        if not ap.active:
            break
    s = ap.summary()
    return {"completed": s["completed"], "held": s["held"], "reason": s["status_reason"], "altitude_dev_ft": s.get("altitude_dev_ft", math.nan),
            "gamma_dev_deg": s.get("gamma_dev_deg", math.nan), "psi_dev_deg": s.get("psi_dev_deg", math.nan),
            "max_abs_beta_deg": s.get("max_abs_beta_deg", math.nan), "configuration": s["configuration"]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--severity", default="moderate", choices=[k for k in TURBULENCE if k != "none"])
    a = p.parse_args()
    print(f"JSBSim milspec {a.severity} turbulence, seeds 1..{a.seeds}: median (max) over the seeds")
    print("aircraft  law                     completed held  altitude_dev ft   gamma_dev deg    psi_dev deg      max beta deg")
    for aircraft, h, v in CASES:
        for label, turb in (("calm law (before)", False), ("turbulence config", None)):
            rows = [flight(aircraft, h, v, a.severity, seed, turb) for seed in range(1, a.seeds + 1)]
            cells = []
            for key in ("altitude_dev_ft", "gamma_dev_deg", "psi_dev_deg", "max_abs_beta_deg"):
                vals = [r[key] for r in rows]
                cells.append(f"{statistics.median(vals):7.3g} ({max(vals):7.3g})")
            done, held = sum(r["completed"] for r in rows), sum(r["held"] for r in rows)
            print(f"{aircraft:9s} {label:23s} {done}/{len(rows):<8d}{held}/{len(rows):<3d} " + "  ".join(cells))
            for r in rows:
                if not r["completed"]:
                    print(f"          stopped: {r['reason']}")


if __name__ == "__main__":
    main()
