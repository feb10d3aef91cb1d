"""Spent stages and the fairing in a flight (flight/footprint.py), docs/model.md §6.3; the
footprint statistics are tests/analysis/test_footprints.py's.

* B1 nominal: stage 1, stage 2 and the fairing land east of the launch site; the orbiting final
  stack, flown as a ballistic body, stays up (NaN); a flight that never separates drops nothing;
  the fairing goes with the stage its jettison count names; the main flight's numbers do not
  depend on the footprints.
"""
import math
from pathlib import Path

import pandas as pd
import pytest

from bellerophon.analysis import footprints
from bellerophon.errors import InputError
from bellerophon.flight import footprint, simulate
from bellerophon.flight.output import spent_bodies, summary_columns
from bellerophon.params import pack
from bellerophon.params.types import SpentBody
from bellerophon.vehicle import load_vehicle

LAUNCH = (28.5, -80.6)


# --------------------------------------------------------------------------- flights


@pytest.fixture(scope="module")
def b1():
    vehicle = load_vehicle()
    return vehicle, simulate.run_flight(vehicle, history_dt=10.0)


def test_b1_spent_stages_and_fairing_land_east_of_the_launch_site(b1):
    vehicle, result = b1
    s = result.summary
    assert s["status"] == "orbit"
    assert spent_bodies(3) == ("stage1", "stage2", "fairing")
    assert not any(c.name.startswith("impact_") and "stage3" in c.name for c in summary_columns(3))
    for body, separation in (("stage1", "burnout_time_stage1_s"), ("stage2", "burnout_time_stage2_s"),
                             ("fairing", "burnout_time_stage1_s")):
        lat, lon = s[f"impact_lat_{body}_deg"], s[f"impact_lon_{body}_deg"]
        t, speed = s[f"impact_time_{body}_s"], s[f"impact_speed_{body}_m_per_s"]
        assert math.isfinite(lat) and math.isfinite(lon), body
        assert lon > LAUNCH[1] + 5.0 and abs(lat - LAUNCH[0]) < 7.0, body     # east, along the launch azimuth
        assert t > s[separation] + 600.0, body                            # a slow descent through the air
        assert 5.0 < speed < 40.0, body                                   # at terminal speed
    # the fairing (k = C_D A/m = 0.096 m²/kg) lands after stage 1 (0.044 m²/kg), a few km from it
    assert s["impact_time_fairing_s"] > s["impact_time_stage1_s"] + 100.0
    e, n = footprints.local_east_north_km([s["impact_lat_fairing_deg"]], [s["impact_lon_fairing_deg"]],
                                          s["impact_lat_stage1_deg"], s["impact_lon_stage1_deg"])
    assert 1.0 < math.hypot(e[0], n[0]) < 20.0
    assert s["impact_lon_stage2_deg"] > s["impact_lon_stage1_deg"] + 20.0   # thousands of km further


def test_b1_final_stack_in_orbit_has_no_impact(b1):
    """Stage 3 stays on the payload; flown as a ballistic body from the end of the flight it never
    lands: NaN and the reason."""
    vehicle, result = b1
    p = pack(vehicle)
    last = result.history.iloc[-1]
    rel = footprint.Release(float(last["t_s"]), tuple(last[[f"r_eci_{a}_m" for a in "xyz"]]),
                            tuple(last[[f"v_eci_{a}_m_per_s" for a in "xyz"]]))
    stage3 = SpentBody("stage3", 3, vehicle.get("stage3.inert_mass_kg"), 0.85 * 0.22, 1.2)
    impact = footprint.fly_one(p, stage3, rel)
    assert impact.status == "in_orbit" and "orbit" in impact.reason
    assert all(math.isnan(x) for x in (impact.t, impact.lat, impact.lon, impact.speed))
    assert footprint.impact_si([impact], ["stage3"])["impact_lat_stage3"] != footprint.impact_si([impact], ["stage3"])["impact_lat_stage3"]


def test_the_main_flight_does_not_depend_on_the_footprints(b1, monkeypatch):
    vehicle, result = b1
    monkeypatch.setattr(simulate, "pack", lambda v: pack(v)._replace(spent=()))
    bare = simulate.run_flight(vehicle, history_dt=10.0)
    impact = [c for c in result.summary if c.startswith("impact_")]
    assert len(impact) == 12 and all(math.isnan(bare.summary[c]) for c in impact)
    assert {c: v for c, v in bare.summary.items() if c not in impact} == \
           {c: v for c, v in result.summary.items() if c not in impact}
    pd.testing.assert_frame_equal(bare.history, result.history)


def test_a_flight_that_never_separates_drops_nothing():
    """Stage 1 at 0.1 kN cannot lift 212 kg: the flight ends during the stage-1 burn."""
    vehicle = load_vehicle().with_overrides({"stage1.thrust_vac_kN": 0.1})
    p = pack(vehicle)
    result = simulate.run_flight(vehicle)
    assert result.summary["status"] in ("impact", "loss_of_control")
    assert all(math.isnan(result.summary[c]) for c in result.summary if c.startswith("impact_"))
    impacts = footprint.fly_spent_bodies(p, {})
    assert [i.status for i in impacts] == ["not_separated"] * 3
    assert "before the separation of stage 1" in impacts[0].reason


def test_the_fairing_goes_with_its_jettison_stage():
    base = load_vehicle()
    with2 = simulate.run_flight(base.with_overrides({"fairing.jettison_stage_count": 2})).summary
    assert math.isfinite(with2["impact_lat_fairing_deg"])
    e, n = footprints.local_east_north_km([with2["impact_lat_fairing_deg"]], [with2["impact_lon_fairing_deg"]],
                                          with2["impact_lat_stage2_deg"], with2["impact_lon_stage2_deg"])
    assert math.hypot(e[0], n[0]) < 300.0                      # near stage 2's, 3000 km from stage 1's
    p = pack(base.with_overrides({"fairing.jettison_stage_count": 3}))
    fairing = footprint.fly_one(p, p.spent[-1], None)
    assert fairing.status == "not_separated" and "is the last stage" in fairing.reason
    none = pack(base.with_overrides({"fairing.mass_kg": 0.0}))
    assert footprint.fly_one(none, none.spent[-1], footprint.Release(0.0, (7e6, 0.0, 0.0), (0.0, 7e3, 0.0))).status == "no_body"


def test_a_separating_stage_needs_its_drag_keys(tmp_path):
    src = Path(load_vehicle().source).parent
    for f in src.iterdir():
        (tmp_path / f.name).write_text(f.read_text())
    text = (src / "vehicle.toml").read_text()
    (tmp_path / "vehicle.toml").write_text(text.replace("spent_drag_area_m2 = 0.27", "", 1))
    with pytest.raises(InputError, match=r"stage2\.spent_drag_area_m2: a required key for a stage that separates"):
        load_vehicle(tmp_path)
    with pytest.raises(InputError, match=r"fairing\.drag_coeff: expected a number in \[0, 10\], got -1"):
        load_vehicle().with_overrides({"fairing.drag_coeff": -1.0})
    # the last stage needs none, and may carry them
    assert load_vehicle().with_overrides({"stage3.spent_drag_area_m2": 0.2}).get("stage3.spent_drag_area_m2") == 0.2
