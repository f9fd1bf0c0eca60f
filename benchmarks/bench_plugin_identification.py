"""Derivatives at an untrimmed engagement: identified on a trimmed copy (``trim-copy``, the default) against
linearized about the user's exact state copied into the second FDM without a trim (``state-copy``), and what each
flies. The state: the user's c172p trimmed at 4000 ft / 90 KCAS, then full throttle for 15 s (climbing at about
12 deg, rolling off with the propeller's torque); engaged, then a 90-deg right turn at 3 deg/s.

    python benchmarks/bench_plugin_identification.py
"""

from __future__ import annotations

import math

import autopilot
from autopilot.host.jsbsim_adapter import FDM

KEYS = ("Z_alpha", "Z_de", "M_alpha", "M_q", "M_de", "Y_beta", "L_beta", "L_p", "L_r", "L_da", "N_beta", "N_r",
        "N_dr", "N_da")


def session(identification: str):
    fdm = FDM("c172p").raw
    fdm["ic/h-sl-ft"] = 4000.0
    fdm["ic/vc-kts"] = 90.0
    fdm["propulsion/set-running"] = -1
    fdm.run_ic()
    fdm.do_trim(1)
    ap = autopilot.attach(fdm, identification=identification)
    fdm["fcs/throttle-cmd-norm"] = 1.0
    for _ in range(15 * 120):
        ap.run()
    assert ap.engage(), ap.status_reason
    d = ap.law.nominal
    for _ in range(3 * 120):
        ap.run()
    ap.command(psi_deg=math.degrees(fdm["flight-path/psi-gt-rad"]) + 90.0, rate_deg_s=3.0)
    for _ in range(40 * 120):
        ap.run()
    return d, ap.summary(), ap.identify_s[0]


def main() -> None:
    res = {m: session(m) for m in ("trim-copy", "state-copy")}
    (d0, s0, t0), (d1, s1, t1) = res["trim-copy"], res["state-copy"]
    print("derivative    trim-copy   state-copy   difference")
    for k in KEYS:
        a, b = getattr(d0, k), getattr(d1, k)
        rel = abs(b - a) / abs(a) if a else float("nan")
        print(f"  {k:10s} {a:11.4g} {b:12.4g}   {100 * rel:6.1f} %")
    print(f"identification time: trim-copy {t0:.3f} s, state-copy {t1:.3f} s (plus loading the copy once)")
    for name, s in (("trim-copy", s0), ("state-copy", s1)):
        e = s["engagements"][0]
        print(f"{name:11s} gamma/bank {s['gamma_per_bank']:.2e}  gamma_dev {s['gamma_dev_deg']:.4f} deg  psi_dev "
              f"{s['psi_dev_deg']:.4f} deg  max beta {s['max_abs_beta_deg']:.3f} deg  engagement gamma "
              f"{e['engage_gamma_dev_deg']:.4f} / bank {e['engage_bank_dev_deg']:.3f} deg  {s['derivatives']}")


if __name__ == "__main__":
    main()
