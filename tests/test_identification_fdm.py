"""The FDM the identification flies on (``flight._derivatives``: an FDM of its own since 6de6b1a) loads the flight's
model: ``FDM(name, variant=fdm.variant_request)``. With ``variant=fdm.variant`` (the built variant's name) the
automatic choice's folder with its unit repairs ("original" with the L410's propeller read in inches) came back as
the package's folder without them, and the L410 and the p51d no longer trimmed at their cruise (margins and
fleet: TrimError on every flight)."""

from __future__ import annotations

import pytest


@pytest.mark.jsbsim
def test_a_rebuilt_fdm_loads_the_same_model():
    from autopilot.host.jsbsim_adapter import FDM

    f = FDM("L410")
    assert f.variant_request is None and f.variant_info.meta.get("unit_repairs")
    again = FDM(f.name, variant=f.variant_request, dt_s=f.dt_s)
    assert again.variant_info.aircraft_dir == f.variant_info.aircraft_dir
    by_name = FDM(f.name, variant=f.variant)  # what the identification was given before: another folder
    assert by_name.variant_info.aircraft_dir != f.variant_info.aircraft_dir


@pytest.mark.jsbsim
@pytest.mark.slow
def test_l410_is_identified_on_its_own_model_and_trims_at_cruise():
    """The L410 at its fleet cruise (12000 ft / 160 KCAS) prepares as ``autopilot fly`` does: its identification
    trims (it did not on the unrepaired folder: udot/g = -0.129 left)."""
    from autopilot.host import wiring
    from autopilot.margins.run import condition_plan

    host = wiring.prepare(condition_plan("L410", 12000.0, 160.0))
    assert host.derivatives.meta.get("variant", host.fdm.variant) == host.fdm.variant
    assert "identified at 12000 ft, 160 KCAS" in host.derivatives_source
