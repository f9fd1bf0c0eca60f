"""How much of a campaign stop's window the track fade had the track channel's authority (a study, issue 12).

For each stopped job of a campaign run (``results.jsonl``), the flight (or its straight twin) is flown again as the
campaign flies it (:func:`study_severe_stops.fly`); over the last ``--window-s`` seconds before the stop (the
monitor's sustained-error window) it prints the fraction of time the track fade's authority
``s = TrackFade.authority(n)`` was below 1 (the track channel faded, the roll hold acting) and its mean, the load
factor's range, the bank's range against the reference bank +- the bank protection's margin, and the track error
at the window's start and end. A stop with ``s < 1`` for a small fraction of its window is not the fade's: the
track channel had its authority and did not close the error.

Run: ``nice -n 10 .venv/bin/python benchmarks/study_fade_authority.py runs/out/severe [--campaign FILE]
[--only 8,98] [--window-s 5]``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

DEG = 180.0 / math.pi


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", help="campaign run folder (its results.jsonl)")
    ap.add_argument("--campaign", default=str(Path(__file__).resolve().parents[1] / "runs/campaigns/turbulence_severe.toml"),
                    help="the campaign file the run flew (default: the severe campaign)")
    ap.add_argument("--only", default="", help="comma-separated job indices")
    ap.add_argument("--window-s", type=float, default=5.0)
    args = ap.parse_args(argv)
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from study_severe_stops import fly

    from autopilot.campaign.spec import load_campaign
    from autopilot.laws.common.track_fade import TrackFade

    spec = load_campaign(args.campaign)
    rows = [json.loads(x) for x in (Path(args.run) / "results.jsonl").read_text().splitlines() if x.strip()]
    stops = sorted((r for r in rows if r["status"] == "failed"), key=lambda r: r["index"])
    if args.only:
        keep = {int(v) for v in args.only.split(",")}
        stops = [r for r in stops if r["index"] in keep]
    for r in stops:
        twin = r["reason"].startswith("twin")
        res, host = fly(spec, r["index"], twin, no_stops=False)
        fade = getattr(host.law.config, "track_fade", None) or TrackFade()
        gV = host.law.nominal.g_over_V
        log = res.log
        t = log.time_s.to_numpy()
        t_stop = float(t[-1])
        w = t >= t_stop - args.window_s
        n_g = (log.q_w_rad_s.to_numpy()[w] + gV * np.cos(log.phi_rad.to_numpy()[w])) / gV
        s = np.array([fade.authority(x * gV, gV) for x in n_g])
        phi = log.phi_rad.to_numpy()[w] * DEG
        dev = log.psi_dev_rad.to_numpy()[w] * DEG
        print(f"job {r['index']:3d} draw {r['draw']:3d} {r['aircraft']:6s} {r['autopilot']:11s} "
              f"{'twin' if twin else 'turn'}: {res.stop_reason[:100]}")
        print(f"    last {args.window_s:g} s: faded (s < 1) {np.mean(s < 1.0) * 100:.0f} % of the time, mean s "
              f"{s.mean():.2f}; load {n_g.min():+.2f} .. {n_g.max():+.2f} g; bank {phi.min():+.1f} .. {phi.max():+.1f} "
              f"deg (bank margin {fade.bank_margin_deg:g} deg); track error {dev[0]:+.1f} -> {dev[-1]:+.1f} deg")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
