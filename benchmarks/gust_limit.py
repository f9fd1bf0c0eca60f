"""What limits the gust response: measured gust -> flight-path transfer functions, closed loop against fixed controls.

Each aircraft flies straight and level for ``--duration`` s in moderate MIL-F-8785C gusts (the host's seeded Dryden
model, the same gusts for every row) three times: with the controls held at trim (the airframe's own gust
response), with the decoupling law, and with its measured-acceleration form. From the logs: the frequency response
``H(w) = gamma(jw) / alpha_g(jw)`` from the vertical gust's angle of attack ``alpha_g = w_g / V0`` to gamma (Welch
cross-spectra, 8-s segments), and the gust sensitivity ``S(w) = |H_closed| / |H_fixed|``. Printed per aircraft: the
frequency below which the law halves the gust response (S <= 0.5), the law's error-pole radius, and the
right-half-plane zero of the elevator -> q_w map (the limit named in the README); the figure
``runs/compare/gust_limit.png`` draws S(w) with both marked. Run:
``nice -n 10 .venv/bin/python benchmarks/gust_limit.py [--aircraft c172p,f16,737] [--duration 120]``.
"""

from __future__ import annotations

import argparse
import math
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np
import tomli_w

ROOT = Path(__file__).resolve().parents[1]
FLIGHTS = {"c172p": "runs/compare/c172p_turn90.toml", "f16": "runs/turn90.toml", "737": "runs/737-turn90.toml",
           "T38": "runs/T38-turn90.toml", "c172x": "runs/compare/c172x_turn90.toml"}


class FixedControls:
    """Surfaces held at trim, throttle at trim: the airframe's own response (not a control law)."""

    state_names: tuple[str, ...] = ()
    output_names = ("elevator_cmd_rad", "aileron_cmd_rad", "rudder_cmd_rad", "throttle_cmd_norm")
    config = None

    def __init__(self, trim):
        self.trim = trim
        self._out = (trim.elevator_rad, trim.aileron_rad, trim.rudder_rad, trim.throttle_norm)

    def initial_state(self):
        return ()

    def step(self, s, x, gamma_cmd_rad, psi_cmd_rad):
        return self._out, ()


def fly(spec, ac: str, kind: str):
    from autopilot.campaign import flights as F
    from autopilot.campaign.perturbations import draw
    from autopilot.host import flight
    from autopilot.host.gusts import GustedLaw

    d = draw(spec, 0)
    plan = F.twin_plan(F.plan_for(spec, d))
    if kind != "fixed":
        res, host = F.fly_draw(spec, d, plan, kind)
        return res.log, host
    fdm = F._fdm(plan.aircraft, plan.dt_s)  # noqa: SLF001 - the campaign's own FDM handling
    F._set_atmosphere(fdm, None, False)  # noqa: SLF001
    plan = F.offset_initial_condition(plan, d)
    F._clean_ic(fdm, plan)  # noqa: SLF001
    host = flight.prepare(plan, fdm=fdm, law_factory=lambda nom, tc, lim, *r: FixedControls(tc),
                          control_units=("rad", "norm-position"))
    host.law = GustedLaw(host.law, series=F.gust_series(spec, d, plan, host))
    res = flight.fly(host)
    return res.log, host


def transfer(log, V0: float, nper: int):
    from scipy.signal import csd, welch

    dt = float(log.time_s.iloc[1] - log.time_s.iloc[0])
    a_g = log.gust_down_fps.to_numpy() / V0
    g = log.gamma_rad.to_numpy()
    g = g - np.mean(g)
    f, pxy = csd(a_g, g, fs=1.0 / dt, nperseg=nper)
    _, pxx = welch(a_g, fs=1.0 / dt, nperseg=nper)
    return 2 * math.pi * f, np.abs(pxy / pxx)


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from autopilot.host.jsbsim_adapter import quiet_stdout
    from autopilot.campaign.spec import load_campaign
    from autopilot.laws.direct.law import rhp_zero
    from autopilot.scenarios.flight_file import load_flight

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--aircraft", default="c172p,f16,737")
    ap.add_argument("--duration", type=float, default=120.0)
    ap.add_argument("--out", type=Path, default=ROOT / "runs" / "compare" / "gust_limit.png")
    args = ap.parse_args()
    names = [a.strip() for a in args.aircraft.split(",") if a.strip()]
    tmp = Path(tempfile.mkdtemp(prefix="gust_limit_"))
    fig, axes = plt.subplots(1, len(names), figsize=(5 * len(names), 4.2), squeeze=False)
    print(f"{'aircraft':8} {'law':10} {'S<=0.5 below':>13} {'error poles':>12} {'RHP zero':>9} "
          f"{'gamma rms fixed/law/incr deg':>30}")
    for ax, ac in zip(axes[0], names):
        flight_file = tmp / f"{ac}_flight.toml"
        flight_file.write_text(replace(load_flight(ROOT / FLIGHTS[ac]), duration_s=args.duration).dumps())
        p = tmp / f"{ac}.toml"
        p.write_text(tomli_w.dumps({"name": "gust", "flights": [str(flight_file)], "n_per_flight": 1, "seed": 21,
                                    "perturbations": {"turbulence": "moderate", "turbulence_source": "host"}}))
        spec = load_campaign(p)
        logs = {}
        with quiet_stdout():
            for kind in ("fixed", "decoupling", "incremental"):
                logs[kind], host = fly(spec, ac, kind)
                if kind == "decoupling":
                    law = host.law.inner
                    z = rhp_zero(law.law.constants) if hasattr(law, "law") and hasattr(law.law, "constants") \
                        else None
                    poles = getattr(getattr(law, "law", None), "gains", None)
                    if poles is not None:
                        radius = max(abs(complex(q)) for q in poles.gamma_error_poles)
                    else:   # the two-loop law: its Eq. 29 gamma poles
                        radius = max(abs(complex(q)) for q in law.config.gamma_poles)
                    rep = getattr(getattr(law, "selection", None), "representation", "?")
        V0 = float(logs["fixed"].vt_fps.iloc[0])
        nper = int(round(8.0 / float(logs["fixed"].time_s.iloc[1])))
        w, h_fixed = transfer(logs["fixed"], V0, nper)
        rms = {k: float(np.degrees(np.std(v.gamma_rad))) for k, v in logs.items()}
        band = {}
        for kind in ("decoupling", "incremental"):
            _, h = transfer(logs[kind], V0, nper)
            S = h / h_fixed
            above = np.where((w > 0.3) & (S > 0.5))[0]   # the first resolved frequency where S > 0.5
            band[kind] = float(w[above[0]]) if above.size else math.nan
            m = w > 0.2
            ax.semilogx(w[m], S[m], label=f"{kind} (S<=0.5 below {band[kind]:.2g} rad/s)")
        if z:
            ax.axvline(z, color="r", ls="--", lw=1, label=f"elevator RHP zero {z:.3g} rad/s")
        if math.isfinite(radius):
            ax.axvline(radius, color="k", ls=":", lw=1, label=f"error poles {radius:.2g} rad/s")
        ax.axhline(1.0, color="0.5", lw=0.8)
        ax.set_ylim(0, 2.0)
        ax.set_xlabel("frequency [rad/s]")
        ax.set_ylabel("|gamma/alpha_g| closed loop / fixed controls")
        ax.set_title(f"{ac} ({rep} law), moderate gusts")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
        print(f"{ac:8} {rep:10} {band['decoupling']:10.2g}/{band['incremental']:<4.2g} {radius:10.3g} "
              f"{(z or math.nan):9.3g} {rms['fixed']:10.3f}/{rms['decoupling']:.3f}/{rms['incremental']:.3f}")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
