"""The fleet's flights do not depend on what their worker flew before (a fresh FDM per flight, as the campaigns'
:data:`autopilot.campaign.flights.REUSE_FDM`): the same figures, to the bit, in either order in one process and
with one worker or two. Before, the fleet reused the worker's FDM per aircraft (reset, refilled): measured, the
c172p's turn90 after its climb vs before it, gamma_per_bank 1.7151242438628622e-4 vs 1.7151242438604157e-4 and
every other figure in the 12th-14th digit."""

from __future__ import annotations

import pytest

from autopilot.campaign import fleet
from autopilot.campaign import flights as cf

FLIGHTS = (fleet.FleetFlight("c172p", "turn90"), fleet.FleetFlight("c172p", "climb"))
KEYS = fleet.ROW_KEYS + ("status", "reason", "held", "altitude_ft", "speed_kcas", "law")


def _figures(row):
    return {k: row.get(k) for k in KEYS}


@pytest.mark.jsbsim
@pytest.mark.slow
def test_fleet_flights_are_the_same_in_either_order_in_one_process():
    out = []
    for order in ((0, 1), (1, 0)):
        cf._FDMS.clear()  # noqa: SLF001 - each order starts as a new worker would
        out.append({i: _figures(fleet.fly_fleet_flight(FLIGHTS[i], i)) for i in order})
    assert all(r["status"] == "completed" for r in out[0].values()), out[0]
    for i in (0, 1):
        assert repr(out[0][i]) == repr(out[1][i]), (FLIGHTS[i], out[0][i], out[1][i])


@pytest.mark.jsbsim
@pytest.mark.slow
def test_one_worker_or_two_fly_the_same_cells(tmp_path):
    """The campaign runner's local workers: one worker flying both flights (the second after the first, in the
    same process) or two (each flight first in its process), the flights in reverse order: the same cells."""
    from autopilot.campaign.runner import read_results

    tables = []
    for workers, flights in ((1, FLIGHTS), (2, FLIGHTS[::-1])):
        spec = fleet.FleetSpec(flights, kinds=(("c172p", "piston-single"),))
        _, out = fleet.run_fleet(spec, tmp_path / f"w{workers}", workers=workers, progress=False)
        rows = read_results(out / "results.jsonl")
        tables.append({(r["aircraft"], r["flight"]): _figures(r) for r in rows.values()})
    assert sorted(tables[0]) == sorted(tables[1]) == [("c172p", "climb"), ("c172p", "turn90")]
    for k in tables[0]:
        assert repr(tables[0][k]) == repr(tables[1][k]), (k, tables[0][k], tables[1][k])
