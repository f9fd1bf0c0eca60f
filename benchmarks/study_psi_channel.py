"""Every term of the direct law's track (psi) channel over one campaign flight's window (a study, issue 12).

The flight (``--draw``, ``--autopilot``, ``--twin`` of a campaign file) is flown again as the campaign flies it,
with the Python step of :class:`~autopilot.laws.direct.six_dof.HostDirectAutopilot` (``AUTOPILOT_COMPILED=0`` and the
unfused method: the same floats as the fused and compiled forms) and its pieces recorded at every frame:

* the psi error about the law's own reference model ``e = psi - psi_m`` and its rates, the Eq. 14 terms of the psi
  command ``v2`` (``a e``, ``b e'``, ``c e''``, ``k z`` in rad/s^3 of psi''') and the integrator ``z``;
* the track channel's roll acceleration ``p_dot_track`` (the law's aileron through the model's roll row), the fade's
  authority ``s`` and the roll hold's blend, the bank protection's barrier ``[lo, hi]`` (its margin about the
  reference bank) and the roll acceleration that flies after it, the aileron before / after its throw;
* the bank the track channel asks for, read from its command as a level turn would need it:
  ``phi_ask = atan(psi_dot_ask / (g/V))`` with ``psi_dot_ask`` the psi rate the error loop would settle to
  (``psi_m' - a e / b - ...``: printed as ``e`` times the loop's steady rate gain ``a / b``);
* the measured bank, load factor and what limits the roll (``limit``: fade / barrier-hi / barrier-lo / throw).

Printed: a table at ``--every`` s over ``[--t0, --t1]`` and, over the window, the fraction of frames each element
changed the roll command and the mean bank asked vs. flown.

Run: ``nice -n 10 .venv/bin/python benchmarks/study_psi_channel.py [--campaign FILE] --draw 4 --t0 22 --t1 31``.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

import numpy as np

DEG = 180.0 / math.pi


def record(spec, draw: int, autopilot: str, twin: bool, table=None):
    """Fly the draw with the Python step recorded; returns ``(result, host, rows)`` (one dict per frame)."""
    os.environ["AUTOPILOT_COMPILED"] = "0"
    from autopilot.campaign.flights import fly_one_draw
    from autopilot.laws.common.track_fade import TrackFade
    from autopilot.laws.direct import six_dof
    from autopilot.laws.direct.law import DirectAutopilot

    rows: list[dict] = []
    cur: dict = {}
    orig_core, orig_roll, orig_fused = DirectAutopilot.core, TrackFade.roll_command, six_dof._fused_step
    orig_step = six_dof.HostDirectAutopilot.step

    def core(self, q_w, q, p, r, phi, beta, gamma, psi_meas, state, gamma_cmd_rad, psi_cmd_rad, params=None):
        out = orig_core(self, q_w, q, p, r, phi, beta, gamma, psi_meas, state, gamma_cmd_rad, psi_cmd_rad, params)
        from autopilot.conventions import wrap_pi

        pm, pm1, pm2, pz = state[4], state[5], state[6], state[7]
        P = self._p
        e = wrap_pi(psi_meas - pm)
        cur.update(psi_err=e, psi_m=pm, psi_m_rate=pm1, psi_m_acc=pm2, z=pz, da_law=out[1], a=P.a, b=P.b, c=P.c,
                   k=P.k_int, gV=self.gV)
        return out

    def roll(self, p_dot_track, n_rad_s, g_over_V, p_rad_s, phi_rad, psi_ref_rate_rad_s, psi_ref_acc_rad_s2,
             g_over_vt_rad_s=0.0, roll_dist_rad_s2=0.0):
        p_dot, s = orig_roll(self, p_dot_track, n_rad_s, g_over_V, p_rad_s, phi_rad, psi_ref_rate_rad_s,
                             psi_ref_acc_rad_s2, g_over_vt_rad_s, roll_dist_rad_s2)
        g_v = g_over_vt_rad_s if g_over_vt_rad_s > 0.0 else g_over_V
        u = psi_ref_rate_rad_s / g_v
        phi_ref = math.atan(u)
        e, e_dot = phi_rad - phi_ref, p_rad_s - psi_ref_acc_rad_s2 / g_v / (1.0 + u * u)
        w = self.roll_omega_rad_s
        blend = s * p_dot_track + (1.0 - s) * (-2.0 * self.roll_zeta * w * e_dot - w * w * e) if s < 1.0 \
            else p_dot_track
        m = self.bank_margin_deg / DEG
        om = self.bank_omega_rad_s
        hi = -om * om * (e - m) - 2.0 * om * e_dot - roll_dist_rad_s2
        lo = -om * om * (e + m) - 2.0 * om * e_dot - roll_dist_rad_s2
        cur.update(d_hat=roll_dist_rad_s2, p_dot_track=p_dot_track, s=s, p_dot_blend=blend, hi=hi, lo=lo, p_dot_fly=p_dot, phi_ref=phi_ref,
                   g_v=g_v)
        return p_dot, s

    def step(self, s, x, gamma_cmd_rad, psi_cmd_rad):
        cur.clear()
        out, xd = orig_step(self, s, x, gamma_cmd_rad, psi_cmd_rad)
        cur.update(phi=s[0], p=s[1], psi=s[9], vt=s[10], aileron=out[1], sat=out[5], z_dot=xd[7], n_g=out[4] / self.law.gV,
                   trim_aileron=self.trim.aileron_rad, la_min=self.limits[1].min_rad, la_max=self.limits[1].max_rad)
        rows.append(dict(cur))
        return out, xd

    DirectAutopilot.core, TrackFade.roll_command = core, roll
    six_dof._fused_step = lambda law: law.step  # the unfused bound method (HostDirectAutopilot.step)
    six_dof.HostDirectAutopilot.step = step
    try:
        res, host = fly_one_draw(spec, draw, twin=twin, autopilot=autopilot, autopilot_table=table)
    finally:
        DirectAutopilot.core, TrackFade.roll_command, six_dof._fused_step = orig_core, orig_roll, orig_fused
        six_dof.HostDirectAutopilot.step = orig_step
    return res, host, rows


def limiter(r: dict) -> str:
    """Which element set the roll command of this frame."""
    if "p_dot_track" not in r:
        return "-"
    if r["aileron"] <= r["la_min"] + 1e-9 or r["aileron"] >= r["la_max"] - 1e-9:
        return "throw"
    if r["p_dot_fly"] == r["hi"] and r["p_dot_blend"] > r["hi"]:
        return "barrier-hi"
    if r["p_dot_fly"] == r["lo"] and r["p_dot_blend"] < r["lo"]:
        return "barrier-lo"
    if r["s"] < 1.0:
        return "fade"
    return "track"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--campaign", default=str(Path(__file__).resolve().parents[1] / "runs/campaigns/turbulence_severe.toml"))
    ap.add_argument("--draw", type=int, default=4)
    ap.add_argument("--autopilot", default="decoupling")
    ap.add_argument("--twin", action="store_true")
    ap.add_argument("--t0", type=float, default=20.0)
    ap.add_argument("--t1", type=float, default=31.0)
    ap.add_argument("--every", type=float, default=0.25)
    args = ap.parse_args(argv)
    from autopilot.campaign.spec import load_campaign

    spec = load_campaign(args.campaign)
    res, host, rows = record(spec, args.draw, args.autopilot, args.twin)
    log = res.log
    print(f"draw {args.draw} {args.autopilot} {'twin' if args.twin else 'turn'}: completed {res.completed} "
          f"{res.stop_reason}")
    t = log.time_s.to_numpy()
    if len(rows) < len(t):
        print(f"(recorded {len(rows)} frames, log {len(t)} rows)")
    dt = float(t[1] - t[0])
    r0 = rows[0]
    print(f"psi channel: a {r0['a']:.3g} b {r0['b']:.3g} c {r0['c']:.3g} k {r0['k']:.3g} (error poles "
          f"{[f'{complex(z):.3g}' for z in host.law.gains.psi_error_poles]}), frame {dt:g} s")
    hdr = ("t_s", "dev_deg", "e_deg", "e'dps", "z_degs", "aE", "bE'", "cE''", "kZ", "pd_trk", "s", "pd_blend", "lo",
           "hi", "pd_fly", "bank", "bank_ref", "n_g", "ail_deg", "limit")
    print(" ".join(f"{h:>8s}" for h in hdr))
    every = max(1, int(round(args.every / dt)))
    win = []
    for i, r in enumerate(rows[: len(t)]):
        ti = t[i]
        if not args.t0 <= ti <= args.t1 or "p_dot_track" not in r:
            continue
        win.append((i, r))
        if i % every:
            continue
        e = r["psi_err"]
        e1 = r["p"] * 0 + (rows[i]["psi"] - rows[i - 1]["psi"]) / dt - r["psi_m_rate"] if i else 0.0
        print(" ".join(f"{v:8.3f}" if isinstance(v, float) else f"{v:>8s}" for v in (
            ti, log.psi_dev_rad.iloc[i] * DEG, e * DEG, e1 * DEG, r["z"] * DEG, r["a"] * e, r["b"] * e1, 0.0,
            r["k"] * r["z"], r["p_dot_track"], r["s"], r["p_dot_blend"], r["lo"], r["hi"], r["p_dot_fly"],
            r["phi"] * DEG, r["phi_ref"] * DEG, r["n_g"], r["aileron"] * DEG, limiter(r))))
    if win:
        lim = [limiter(r) for _, r in win]
        print("over the window: " + ", ".join(f"{k} {100 * lim.count(k) / len(lim):.0f} %" for k in sorted(set(lim))))
        ph = np.array([r["phi"] for _, r in win]) * DEG
        err = np.array([r["psi_err"] for _, r in win]) * DEG
        print(f"bank flown mean {ph.mean():+.1f} deg (min {ph.min():+.1f}, max {ph.max():+.1f}); psi error about the "
              f"law's reference mean {err.mean():+.1f} deg; integrator z {win[0][1]['z'] * DEG:+.2f} -> "
              f"{win[-1][1]['z'] * DEG:+.2f} deg s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
