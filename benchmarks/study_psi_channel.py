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
        extra = (roll_dist_rad_s2,) if roll_dist_rad_s2 else ()  # (a law without the observer: the old signature)
        p_dot, s = orig_roll(self, p_dot_track, n_rad_s, g_over_V, p_rad_s, phi_rad, psi_ref_rate_rad_s,
                             psi_ref_acc_rad_s2, g_over_vt_rad_s, *extra)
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
    import pandas as pd

    from autopilot.campaign.spec import load_campaign

    spec = load_campaign(args.campaign)
    res, host, rows = record(spec, args.draw, args.autopilot, args.twin)
    log = res.log
    print(f"draw {args.draw} {args.autopilot} {'twin' if args.twin else 'turn'}: completed {res.completed} "
          f"{res.stop_reason}")
    t = log.time_s.to_numpy()
    rows = rows[len(rows) - len(t):]  # the first calls are initial_state's (the bumpless start), not frames
    dt = float(t[1] - t[0])
    R = pd.DataFrame(rows)
    R["t"] = t
    R["dev_deg"] = log.psi_dev_rad.to_numpy() * DEG
    R["limit"] = [limiter(r) for r in rows]
    if "p_dot_fly" in R:
        # what the aircraft's roll did beyond what the law's model predicted for the command that flew (0.25 s mean)
        resid = np.gradient(log.p_rad_s.to_numpy(), dt) - R.p_dot_fly.to_numpy()
        R["resid"] = pd.Series(resid).rolling(max(1, int(round(0.25 / dt))), center=True, min_periods=1).mean()
    r0 = rows[0]
    print(f"psi channel: a {r0['a']:.4g} b {r0['b']:.4g} c {r0['c']:.4g} k {r0['k']:.4g} (error poles "
          f"{[f'{complex(z).real:.3g}' for z in host.law.law.gains.psi_error_poles]} 1/s); aileron "
          f"{math.degrees(r0['la_min']):.1f} .. {math.degrees(r0['la_max']):.1f} deg, rate "
          f"{host.law.limits[1].rate_rad_s:g} rad/s; frame {dt:g} s")
    W = R[(R.t >= args.t0) & (R.t <= args.t1) & R.get("p_dot_track", pd.Series(np.nan, index=R.index)).notna()]
    every = max(1, int(round(args.every / dt)))
    cols = {"t_s": W.t, "track_dev_deg": W.dev_deg, "e_law_deg": W.psi_err * DEG, "z_deg_s": W.z * DEG,
            "p_dot_track": W.p_dot_track, "s": W.s, "lo": W.lo, "hi": W.hi, "p_dot_fly": W.p_dot_fly,
            "d_hat": W.get("d_hat", 0.0), "resid": W.resid, "bank_deg": W.phi * DEG, "bank_ref_deg": W.phi_ref * DEG,
            "n_g": W.n_g, "aileron_deg": W.aileron * DEG, "limit": W.limit}
    with pd.option_context("display.width", 250, "display.max_rows", 1000):
        print(pd.DataFrame(cols).iloc[::every].round(2).to_string(index=False))
    if len(W):
        share = W.limit.value_counts(normalize=True)
        print("roll command set by (share of frames): " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in share.items()))
        print(f"bank flown mean {W.phi.mean() * DEG:+.1f} deg ({W.phi.min() * DEG:+.1f} .. {W.phi.max() * DEG:+.1f}); "
              f"law's psi error mean {W.psi_err.mean() * DEG:+.1f} deg; unmodelled roll acceleration mean "
              f"{W.resid.mean():+.2f} rad/s^2; track integrator {W.z.iloc[0] * DEG:+.2f} -> {W.z.iloc[-1] * DEG:+.2f} "
              f"deg s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
