"""Identification (issue 3): physics signs, named modes vs JSBSim's eigenvalues, the linear model against the
simulator, the undefined-A4 case, files, the CLI, and the committed reference derivatives.

Each aircraft is identified once per method (module fixtures). Figures measured on jsbsim 1.3.3 are in the
comments; tolerances are stated in each assert.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from autopilot.errors import UserInputError
from autopilot.models.derivatives import Derivatives

pytestmark = pytest.mark.jsbsim

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = {"f16": (10000.0, 400.0), "c172p": (4000.0, 100.0), "737": (20000.0, 300.0), "T38": (10000.0, 350.0)}


@pytest.fixture(scope="module")
def fdms():
    from autopilot.host.jsbsim_adapter import FDM
    return {name: FDM(name) for name in REFERENCE}


@pytest.fixture(scope="module")
def points(fdms):
    from autopilot.identification import identify
    return {name: identify(fdms[name], *REFERENCE[name]) for name in REFERENCE}


@pytest.fixture(scope="module")
def central(fdms):
    from autopilot.identification import identify
    return {name: identify(fdms[name], *REFERENCE[name], method="central") for name in REFERENCE}


# ------------------------------------------------------------------------------------------------ signs
@pytest.mark.parametrize("name", list(REFERENCE))
def test_signs_the_physics_requires(points, name):
    d = points[name].derivatives
    assert d.Z_alpha > 0  # lift curve slope (A1b form)
    assert d.L_p < 0  # roll damping
    assert d.N_beta > 0  # weathercock stability
    assert d.N_r < 0  # yaw damping (bare airframe)
    assert d.M_q > 0  # pitch damping (A1d form: positive when stable)
    assert d.M_de < 0  # positive elevator command is trailing edge down: nose down on every model
    assert d.L_da > 0  # positive aileron command rolls right on every model
    assert d.N_dr < 0  # positive rudder command yaws left on every model
    assert (d.Z_de > 0) == (name == "f16")  # the f16 model's CL_de is positive; c172p, 737, T38 negative
    assert 0.9 < points[name].alpha_q_coefficient <= 1.0 + 1e-9  # paper: 1; f16 0.932, c172p 0.957
    assert points[name].beta_phi_coefficient == pytest.approx(d.g_over_V, rel=0.01)  # A1a's g/V0 term


def test_f16_is_statically_unstable_in_pitch(points):
    # relaxed static stability: M_alpha < 0 in the paper's form (measured -1.27 1/s^2); short period = two real roots
    assert points["f16"].derivatives.M_alpha < 0
    assert all(abs(z.imag) < 1e-9 for z in points["f16"].modes["short_period"])


@pytest.mark.parametrize("name", list(REFERENCE))
def test_control_derivatives_per_rad_and_per_command(points, name):
    p = points[name]
    for k, g_axis in (("M_de", "elevator"), ("L_da", "aileron"), ("N_dr", "rudder")):
        assert getattr(p.derivatives, k) * p.surface_gains[g_axis] == pytest.approx(p.per_cmd_norm[f"{k}_per_norm"])
    assert p.control_unit == ("norm-position" if name == "T38" else "rad")


# ------------------------------------------------------------------------------------------------ modes
def _rel_to_nearest(z: complex, eigs) -> float:
    return min(abs(z - w) for w in eigs) / abs(z)


@pytest.mark.parametrize("name", list(REFERENCE))
def test_named_modes_are_jsbsim_eigenvalues(points, central, name):
    """Named modes (both methods) equal eigenvalues of JSBSim's own FGLinearization to 1 %.

    Exception: the c172p phugoid of the central-difference method, whose propeller RPM is frozen (a state in
    FGLinearization): -0.035+0.245j vs -0.027+0.242j, 3.8 %; allowed 5 %.
    """
    eig = np.linalg.eigvals(points[name].linearization.A)
    for method, pt in (("fglinearization", points[name]), ("central", central[name])):
        assert set(pt.modes) == {"short_period", "phugoid", "roll", "spiral", "dutch_roll"}
        for mode, zs in pt.modes.items():
            tol = 0.05 if (method, name, mode) == ("central", "c172p", "phugoid") else 0.01
            for z in zs:
                assert _rel_to_nearest(z, eig) < tol, (method, mode, z)
    dr = points[name].modes["dutch_roll"]
    assert abs(dr[0].imag) > 1.0 and dr[0].real < 0  # an oscillatory, damped Dutch roll on all four
    assert points[name].modes["roll"][0].real < -1.0


@pytest.mark.parametrize("name", list(REFERENCE))
def test_central_differences_agree_with_fglinearization(points, central, name):
    """Every derivative within 1 % (or 2e-4 absolute for the near-zero Y_p, Y_r, N_p)."""
    a, b = points[name].derivatives.as_dict(), central[name].derivatives.as_dict()
    for k in a:
        assert abs(a[k] - b[k]) <= 0.01 * abs(a[k]) + 2e-4, (k, a[k], b[k])


# ------------------------------------------------------------------------------------------------ vs simulator
@pytest.fixture(scope="module")
def comparisons(fdms, points):
    from autopilot.identification.validation import compare
    return {(n, m): compare(points[n], fdms[n], m, amplitude_norm=0.01)
            for n in REFERENCE for m in ("aileron_pulse", "elevator_doublet")}


@pytest.mark.parametrize("name", list(REFERENCE))
def test_linear_model_predicts_jsbsim(comparisons, name):
    """Aileron pulse (0.01 cmd, 0.5 s) and elevator doublet (+-0.01 cmd, 0.5 s each) from trim: the paper's linear
    model from the identified derivatives predicts JSBSim's p, phi, alpha, q over 2 s within 5 % of their peaks.

    Measured (jsbsim discretization, p/phi/alpha/q): f16 0.1/0.1/1.4/0.3 %, c172p 0.0/0.2/1.2/1.3 %,
    737 0.0/0.3/0.1/0.4 %, T38 2.9/3.7/0.6/0.3 % (its aileron range kinks at zero: 0.75 vs 1.0 per unit command).
    """
    ail = comparisons[name, "aileron_pulse"].errors
    elev = comparisons[name, "elevator_doublet"].errors
    errs = {"p": ail["p_rad_s"], "phi": ail["phi_rad"], "alpha": elev["alpha_rad"], "q": elev["q_rad_s"]}
    assert max(errs.values()) < 0.05, errs


def test_prediction_is_not_trivial(comparisons):
    c = comparisons["c172p", "elevator_doublet"]
    assert np.max(np.abs(c.jsbsim["q_rad_s"])) > 0.01  # a real response (0.017 rad/s peak)
    wrong = 1.2 * c.linear["q_rad_s"]  # a 20 % wrong model would fail the 5 % bar
    assert np.max(np.abs(wrong - c.jsbsim["q_rad_s"])) / np.max(np.abs(c.jsbsim["q_rad_s"])) > 0.05


# ------------------------------------------------------------------------------------------------ ideal model
@pytest.mark.parametrize("name", ["737", "T38"])
def test_zero_side_force_rudder_uses_the_yaw_moment_form(points, name):
    p = points[name]
    assert p.derivatives.Y_dr == 0.0  # exactly: the aero model has no side force from the rudder
    assert p.ideal is not None and p.ideal.rudder_form == "yaw-moment" and "undefined" in p.ideal_note
    with pytest.raises(UserInputError, match="Y_dr"):
        p.derivatives.ideal(rudder="A4")


@pytest.mark.parametrize("name", ["737", "T38", "f16"])
def test_yaw_moment_reduction_matches_a_beta_nulling_rudder(points, name):
    """Verify Derivatives.ideal(rudder='yaw-moment'): hold beta = 0 with the rudder in the linear lateral model
    (input-output linearization of beta, relative degree 2 through N_dr) and compare p with the reduced
    p_dot = Lbar_p p + Lbar_phi phi + Lbar_da da. The form neglects Y_dr dr (exact for 737/T38; f16 has
    Y_dr = 0.027 1/s, allowed 10 %)."""
    from autopilot.identification.mapping import paper_linear_model
    d = points[name].derivatives
    if name == "f16":
        d = Derivatives.from_mapping(d.as_dict() | {"Y_dr": 0.0})
    ideal = d.ideal(rudder="yaw-moment")
    A, B, _, _ = paper_linear_model(d)
    lat = [2, 3, 4, 5]  # beta p r phi
    Al, Bl = A[np.ix_(lat, lat)], B[np.ix_(lat, [1, 2])]
    c = Al[0]  # beta_dot = c x (no dr term when Y_dr = 0)
    cA, cBa, cBr = c @ Al, c @ Bl[:, 0], c @ Bl[:, 1]
    dt, n = 1e-3, 3000
    x = np.zeros(4)
    xr = np.zeros(2)  # p, phi of the reduced model
    err = peak = 0.0
    for k in range(n):
        da = 0.01 if k < 500 else 0.0
        dr = (-(cA @ x + cBa * da) - 20.0 * (c @ x) - 100.0 * x[0]) / cBr
        x = x + dt * (Al @ x + Bl @ np.array([da, dr]))
        xr = xr + dt * np.array([ideal.Lbar_p * xr[0] + ideal.Lbar_phi * xr[1] + ideal.Lbar_da * da, xr[0]])
        err, peak = max(err, abs(x[1] - xr[0])), max(peak, abs(x[1]))
    assert abs(x[0]) < 1e-9
    assert err / peak < 1e-3


# ------------------------------------------------------------------------------------------------ files
@pytest.mark.parametrize("suffix", [".toml", ".json"])
def test_file_round_trip(points, tmp_path, suffix):
    from autopilot.identification import write_points
    path = write_points(tmp_path / f"id{suffix}", list(points.values()), failed=[(13000.0, 100.0, "no trim")])
    for i, p in enumerate(points.values()):
        assert Derivatives.load(path, point=i) == p.derivatives
    if suffix == ".json":
        doc = json.loads(path.read_text())
        pt = doc["points"][0]
        assert doc["failed"][0]["altitude_ft"] == 13000.0
        assert set(pt["modes"]) == {"short_period", "phugoid", "roll", "spiral", "dutch_roll"}
        assert pt["linearization"]["u_units"] == ["norm"] * 4 and len(pt["linearization"]["A"]) == 12
        assert "fcs/yaw-load-pid" in pt["fcs"]["bypassed_feedback"] + pt["fcs"]["bypassed_replaced"]
        assert pt["trim"]["commands_norm"]["fcs/pitch-trim-cmd-norm"] != 0.0
        assert pt["ideal"]["rudder_form"] == "A4"


@pytest.mark.parametrize("name", list(REFERENCE))
def test_committed_reference_derivatives_are_current(points, name):
    """jsbsim_models/<name>/derivatives.toml equals a fresh identification to 1e-3 (JSBSim's trim converges to about
    1e-4 depending on the state it starts from; regenerate with the command in the file's header if jsbsim or the
    variant changes)."""
    path = ROOT / "jsbsim_models" / name / "derivatives.toml"
    d = Derivatives.load(path)
    fresh = points[name].derivatives.as_dict()
    for k, v in d.as_dict().items():
        assert v == pytest.approx(fresh[k], rel=1e-3, abs=1e-6), k
    assert d.meta["variant"] == points[name].variant


def test_statespace_export(points):
    control = pytest.importorskip("control")
    ss = points["f16"].to_statespace()
    assert ss.nstates == 6
    assert list(ss.state_labels) == ["alpha_rad", "q_rad_s", "beta_rad", "p_rad_s", "r_rad_s", "phi_rad"]
    assert list(ss.input_labels) == ["de_rad", "da_rad", "dr_rad"]
    full = points["f16"].to_statespace(full=True)
    assert np.allclose(np.sort_complex(control.poles(full)), np.sort_complex(points["f16"].eigenvalues))


def test_statespace_export_without_control_is_a_user_error(points, monkeypatch):
    import builtins
    real_import = builtins.__import__

    def fake(name, *a, **k):
        if name == "control":
            raise ImportError(name)
        return real_import(name, *a, **k)
    monkeypatch.setattr(builtins, "__import__", fake)
    with pytest.raises(UserInputError, match="python-control"):
        points["f16"].to_statespace()


# ------------------------------------------------------------------------------------------------ CLI
@pytest.fixture()
def cli(monkeypatch):
    import autopilot.cli as frame  # the CLI imports only the command it runs (the identify module here)
    return frame.main


@pytest.mark.parametrize("method", ["fglinearization", "central"])
def test_cli_single_point_writes_a_loadable_file(cli, tmp_path, capfd, method):
    out = tmp_path / "f16.toml"
    rc = cli(["identify", "--aircraft", "f16", "--altitude-ft", "10000", "--speed-kcas", "400", "--out", str(out),
              "--method", method])
    assert rc == 0
    cap = capfd.readouterr()  # file-descriptor level: JSBSim's C++ banners would show here
    assert "Z_alpha" in cap.out and "JSBSim" not in cap.out and cap.err == ""
    assert Derivatives.load(out).Z_alpha == pytest.approx(1.151, abs=1e-3)


def test_cli_untrimmable_point_is_exit_2_one_line(cli, capfd):
    rc = cli(["identify", "--aircraft", "c172p", "--altitude-ft", "13000", "--speed-kcas", "100"])
    cap = capfd.readouterr()
    err = cap.err
    assert cap.out == ""
    assert rc == 2 and err.count("\n") == 1 and "13000 ft" in err and "trims at" in err and "Traceback" not in err


def test_cli_unknown_aircraft(cli, capsys):
    assert cli(["identify", "--aircraft", "c172", "--altitude-ft", "4000", "--speed-kcas", "100"]) == 2
    err = capsys.readouterr().err
    assert "c172p" in err and err.count("\n") == 1


def test_cli_grid_skips_failures_and_writes_the_rest(cli, tmp_path, capsys):
    """A grid point below the stall (737 clean at 100 KCAS; 180 KCAS trims since our own trim backs JSBSim's up) is
    skipped with its reason and the rest is written."""
    out = tmp_path / "grid.json"
    rc = cli(["identify", "--aircraft", "737", "--altitude-ft", "5000,25000", "--speed-kcas", "100:300:200",
              "--method", "central", "--out", str(out)])
    cap = capsys.readouterr()
    assert rc == 0
    doc = json.loads(out.read_text())
    assert [(p["altitude_ft"], round(p["speed_kcas"])) for p in doc["points"]] == [(5000.0, 300), (25000.0, 300)]
    assert [(f["altitude_ft"], f["speed_kcas"]) for f in doc["failed"]] == [(5000.0, 100.0), (25000.0, 100.0)]
    assert cap.err.count("skipped") == 2


@pytest.mark.parametrize("flag,value", [("--speed-kcas", "300:200:10"), ("--altitude-ft", "abc"),
                                        ("--out", "x.csv")])
def test_cli_bad_values(cli, capsys, flag, value):
    argv = {"--aircraft": "737", "--altitude-ft": "20000", "--speed-kcas": "300"} | {flag: value}
    rc = cli(["identify"] + [t for kv in argv.items() for t in kv])
    assert rc == 2 and flag in capsys.readouterr().err


def test_grid_value_parser():
    from autopilot.cli.identify import parse_values
    assert parse_values("240:360:60", "--speed-kcas") == [240.0, 300.0, 360.0]
    assert parse_values("5000,15000", "--altitude-ft") == [5000.0, 15000.0]
    assert math.isclose(parse_values("1e4", "--altitude-ft")[0], 10000.0)


def test_trust_warnings(points):
    """A point says when it cannot be trusted as the paper's model (measured on jsbsim 1.3.3)."""
    assert any("aileron surface gain kinks" in w for w in points["T38"].warnings)  # -1/+0.75 range at 0
    assert any("q coefficient 0.932" in w for w in points["f16"].warnings)
    assert any("spiral mode is unstable" in w for w in points["f16"].warnings)
    assert points["737"].warnings == ()


@pytest.mark.parametrize("name", ["c172p", "737", "T38", "f16"])
def test_alphadot_separated_vs_folded(fdms, points, name):
    """M_alphadot separated (default) from the model's Cm_alphadot term vs folded: same linear dynamics, same
    Mbar_qw/Mbar_de, Mbar_phi differing by (g/V0) M_alphadot. Measured M_alphadot: c172p 2.07, 737 0.39,
    T38 0.55 1/s, f16 0 (no such term)."""
    from autopilot.identification import identify
    from autopilot.identification.mapping import paper_linear_model
    sep = points[name]
    ds = sep.derivatives
    assert ds.meta["alphadot_form"] == "separated"
    assert (ds.M_alphadot > 0.1) == (name != "f16")  # positive = stabilizing in the A1d form
    # the separated record rebuilds JSBSim's own (folded) alpha and q rows of the same linearization
    lin = sep.linearization
    A, B, _, _ = paper_linear_model(ds, sep.alpha_q_coefficient)
    ia, iq = lin.index("Alpha"), lin.index("Q")
    assert A[1, 0] == pytest.approx(lin.A[iq, ia], rel=1e-9) and A[1, 1] == pytest.approx(lin.A[iq, iq], rel=1e-9)
    assert B[1, 0] * sep.surface_gains["elevator"] == pytest.approx(lin.B[iq, lin.u_names.index("DeCmd")], rel=1e-9)
    # both forms identified back to back (JSBSim's trim lands ~1e-4 apart after the FDM has flown in between)
    sep = identify(fdms[name], *REFERENCE[name], alphadot="separated")
    ds = sep.derivatives
    fold = identify(fdms[name], *REFERENCE[name], alphadot="folded")
    df = fold.derivatives
    assert df.M_alphadot == 0.0
    c = sep.alpha_q_coefficient
    assert np.allclose(paper_linear_model(ds, c)[0], paper_linear_model(df, c)[0], rtol=1e-3, atol=1e-5)
    assert sep.ideal.Mbar_qw == pytest.approx(fold.ideal.Mbar_qw, rel=1e-3)
    assert sep.ideal.Mbar_de == pytest.approx(fold.ideal.Mbar_de, rel=1e-3)
    assert sep.ideal.Mbar_phi - fold.ideal.Mbar_phi == pytest.approx(-ds.g_over_V * ds.M_alphadot,
                                                                     rel=1e-2, abs=1e-4)


def test_c172p_alphadot_matches_its_xml_coefficient(fdms, points):
    """Independent check of the separated M_alphadot: the c172p's Cmadot is qbar S cbar (cbar/2V) alpha_dot
    (-7.27), so M_alphadot = 7.27 qbar S cbar^2 / (2 V Iyy)."""
    f = fdms["c172p"]
    f.trim(*REFERENCE["c172p"])
    qbar, S, cbar = f.get("aero/qbar-psf"), f.get("metrics/Sw-sqft"), f.get("metrics/cbarw-ft")
    expected = 7.27 * qbar * S * cbar * cbar / (2.0 * f.get("velocities/vt-fps")) / f.get("inertia/iyy-slugs_ft2")
    assert points["c172p"].derivatives.M_alphadot == pytest.approx(expected, rel=0.01)
