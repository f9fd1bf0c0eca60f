"""The JSBSim adapter and the bare-airframe variants: loading, catalog checks, trim, per-step I/O, FCS sign facts.

Sign facts measured on jsbsim 1.3.3 (bare variants, reference trim points) and pinned here: a positive
``fcs/elevator-cmd-norm`` step pitches the nose down (q_dot < 0), a positive ``fcs/aileron-cmd-norm`` step rolls
right (p_dot > 0) and a positive ``fcs/rudder-cmd-norm`` step yaws left (r_dot < 0) on f16, c172p, 737 and T38.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from autopilot.errors import TrimError, UserInputError

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = {"f16": (10000.0, 400.0), "c172p": (4000.0, 100.0), "737": (20000.0, 300.0), "T38": (10000.0, 350.0)}


def test_only_the_adapter_imports_jsbsim():
    offenders = []
    for path in (ROOT / "autopilot").rglob("*.py"):
        if re.search(r"^\s*(import jsbsim|from jsbsim)", path.read_text(), flags=re.M):
            offenders.append(str(path.relative_to(ROOT)))
    assert offenders == ["autopilot/host/jsbsim_adapter.py"]


def test_no_jsbsim_xml_is_committed():
    files = subprocess.run(["git", "ls-files", "jsbsim_models"], cwd=ROOT, capture_output=True, text=True).stdout
    assert not [f for f in files.split() if f.endswith(".xml")]



@pytest.fixture(scope="module")
def fdms():
    from autopilot.host.jsbsim_adapter import FDM
    return {name: FDM(name) for name in REFERENCE}


@pytest.mark.jsbsim
def test_unknown_aircraft_lists_close_names():
    from autopilot.host.jsbsim_adapter import FDM
    with pytest.raises(UserInputError) as exc:
        FDM("f61")
    msg = str(exc.value)
    assert "\n" not in msg and "'f61'" in msg and "f16" in msg


@pytest.mark.jsbsim
def test_missing_property_is_named(fdms):
    with pytest.raises(UserInputError, match="fcs/no-such-thing"):
        fdms["f16"].node("fcs/no-such-thing")


@pytest.mark.jsbsim
def test_variant_metadata_records_bypassed_fcs(fdms):
    f16 = fdms["f16"].variant_info.meta
    for pid in ("fcs/roll-rate-pid", "fcs/g-load-pid", "fcs/yaw-load-pid"):
        assert pid in f16["bypassed_feedback"] + f16["bypassed_replaced"]
    assert {"fcs/pitch-rate-norm", "fcs/roll-rate-norm", "fcs/yaw-rate-norm"} <= set(f16["bypassed_feedback"])
    assert "fcs/flaperon-mix-rad" in f16["kept"]
    assert fdms["737"].variant_info.meta["bypassed_feedback"] == ["fcs/yaw-damper", "fcs/yaw-damper-final"]
    assert fdms["T38"].variant_info.meta["bypassed_feedback"] == ["fcs/yaw-sas-rate", "fcs/yaw-sas-beta"]
    c172 = fdms["c172p"].variant_info.meta
    assert c172["variant"] == "original" and c172["bypassed_feedback"] == []
    for f in fdms.values():  # generated under the git-ignored cache, never in the package
        assert ".cache" in str(f.variant_info.aircraft_dir)


@pytest.mark.jsbsim
def test_bare_surface_gains_are_the_original_throws(fdms):
    f = fdms["f16"]
    f.trim(*REFERENCE["f16"])
    g = f.surface_gains()
    assert g == pytest.approx({"elevator": 0.436, "aileron": 0.375, "rudder": 0.524}, rel=1e-9)


@pytest.mark.jsbsim
def test_trim_point_and_f16_trim_lands_in_pitch_trim(fdms):
    f = fdms["f16"]
    tp = f.trim(*REFERENCE["f16"])
    assert tp.speed_kcas == pytest.approx(400.0, abs=1e-6)
    assert tp.altitude_ft == pytest.approx(10000.0, abs=1e-6)
    assert tp.commands_norm["fcs/elevator-cmd-norm"] == 0.0
    assert abs(tp.commands_norm["fcs/pitch-trim-cmd-norm"]) > 1e-3
    assert tp.surfaces["fcs/elevator-pos-rad"] == pytest.approx(0.436 * tp.commands_norm["fcs/pitch-trim-cmd-norm"])
    with pytest.raises(Exception):
        tp.alpha_rad = 0.0  # frozen


@pytest.mark.jsbsim
def test_steady_turn_trim(fdms):
    tp = fdms["f16"].trim(10000.0, 400.0, phi_deg=30.0)
    assert tp.phi_rad == pytest.approx(math.radians(30.0))
    s = fdms["f16"].state()
    assert s.phi_rad == pytest.approx(math.radians(30.0), abs=1e-3)


@pytest.mark.jsbsim
def test_untrimmable_point_is_one_line_with_a_hint(fdms):
    with pytest.raises(TrimError) as exc:
        fdms["c172p"].trim(13000.0, 100.0)
    msg = str(exc.value)
    assert "\n" not in msg and "13000 ft" in msg and "100 KCAS" in msg and "trims at" in msg
    # 110 KCAS is below what the 737 can hold at 20000 ft (alpha would pass 20 deg); 180 KCAS, where JSBSim's own
    # trim fails, trims by least squares (alpha 8.9 deg): the message names the band that trims
    with pytest.raises(TrimError, match="trimmable band at 20000 ft: 180-380 KCAS"):
        fdms["737"].trim(20000.0, 110.0)


@pytest.mark.jsbsim
@pytest.mark.parametrize("bad", [{"altitude_ft": float("nan")}, {"speed_kcas": -5.0}, {"phi_deg": 95.0}])
def test_bad_trim_condition_is_user_error(fdms, bad):
    kw = {"altitude_ft": 10000.0, "speed_kcas": 400.0} | bad
    with pytest.raises(UserInputError, match=next(iter(bad))):
        fdms["f16"].trim(**kw)


@pytest.mark.jsbsim
def test_linearize_restores_dt_and_integration(fdms):
    f = fdms["737"]
    f.trim(*REFERENCE["737"])
    lin = f.linearize()
    assert lin.x_names[:4] == ("Vt", "Alpha", "Theta", "Q") and lin.u_names == ("ThtlCmd", "DaCmd", "DeCmd", "DrCmd")
    assert f.raw.get_delta_t() == pytest.approx(1.0 / 120.0)
    assert not f.raw.integration_suspended()
    t0 = f.sim_time_s
    f.step(12)
    assert f.sim_time_s == pytest.approx(t0 + 0.1)


@pytest.mark.jsbsim
def test_state_snapshot_names_and_values(fdms):
    from autopilot.host.jsbsim_adapter import STATE_NAMES, State
    f = fdms["T38"]
    f.trim(*REFERENCE["T38"])
    arr = f.state_array()
    assert arr.shape == (len(STATE_NAMES),)
    s = f.state()
    assert isinstance(s, State) and s.vc_kts == pytest.approx(350.0, abs=1e-3)
    assert math.isnan(s.elevator_pos_rad)  # the T38 aero model has no rad deflection
    assert s.q_w_rad_s == pytest.approx(s.q_rad_s - s.alpha_dot_rad_s)


@pytest.mark.jsbsim
@pytest.mark.parametrize("name", list(REFERENCE))
def test_surface_sign_facts(fdms, name):
    """Positive commands: elevator -> nose down, aileron -> roll right, rudder -> yaw left (0.1 s after a step)."""
    f = fdms[name]
    out = {}
    for axis, rate in (("elevator", "q_rad_s"), ("aileron", "p_rad_s"), ("rudder", "r_rad_s")):
        f.trim(*REFERENCE[name])
        cmd = f.config.surfaces[axis].command
        c0 = f.get(cmd)
        r0 = getattr(f.state(), rate)
        f.set(cmd, c0 + 0.05)
        f.step(12)
        out[axis] = getattr(f.state(), rate) - r0
    assert out["elevator"] < 0 and out["aileron"] > 0 and out["rudder"] < 0, out


@pytest.mark.jsbsim
def test_bare_variant_removes_the_dampers():
    """Stock vs bare yaw damping: the 737 yaw damper and the f16 yaw PID leak into FGLinearization's A."""
    from autopilot.host.jsbsim_adapter import FDM
    res = {}
    for name in ("737", "f16"):
        for variant in ("original", "bare"):
            f = FDM(name, variant=variant)
            f.trim(*REFERENCE[name])
            lin = f.linearize()
            res[name, variant] = lin.A[lin.index("R"), lin.index("R")], lin.A[lin.index("P"), lin.index("R")]
    # measured: 737 N_r -0.40 bare, much more negative stock; f16 L_r +0.59 bare, about +36 stock
    assert res["737", "original"][0] < 2 * res["737", "bare"][0] < 0
    assert res["f16", "bare"][1] < 1.0 < 10.0 < res["f16", "original"][1]


@pytest.mark.jsbsim
def test_commands_write_every_engine(fdms):
    f = fdms["737"]
    f.trim(*REFERENCE["737"])
    f.command(throttle_norm=0.5, elevator_norm=0.01)
    assert [f.get(f"fcs/throttle-cmd-norm[{i}]") for i in range(f.n_engines)] == [0.5, 0.5]
    assert f.get("fcs/elevator-cmd-norm") == 0.01
    with pytest.raises(UserInputError, match="dt_s"):
        f.set_dt(0.0)
    assert np.isfinite(f.state_array()[1:15]).all()
