"""``bellerophon steer``: the pitch program generated for a target orbit.

The optimiser works on the point-mass flight; the written vehicle is then flown again in both
modes. From a deliberately poor start (every free knot at 45 deg) it must still reach the
target in the 3DOF, with the limits it was given, and the written files must reproduce it.
"""
import json

import numpy as np
import pytest

from bellerophon import load_vehicle, run_flight
from bellerophon.cli import main
from bellerophon.studies.steer import Problem, Target, residuals


@pytest.fixture(scope="module")
def poor_start(tmp_path_factory):
    out = tmp_path_factory.mktemp("steer")
    status = main(["steer", "--periapsis-km", "650", "--apoapsis-km", "900", "--start-pitch-deg", "45",
                   "--max-qbar-alpha-Pa-deg", "12000", "--out", str(out)])
    return status, out, json.loads((out / "steer.json").read_text())


def test_reaches_the_target_from_a_poor_start(poor_start):
    status, out, result = poor_start
    s3, s6 = result["summary_3dof"], result["summary_6dof"]
    assert status == 0 and s6["status"] == "orbit"
    assert s3["periapsis_alt_km"] == pytest.approx(650.0, abs=0.5)
    assert s3["apoapsis_alt_km"] == pytest.approx(900.0, abs=0.5)
    assert s3["max_qbar_alpha_Pa_deg"] <= 12000.0 * 1.01
    pitch = result["pitch_deg"]
    assert all(b <= a + 0.05 for a, b in zip(pitch[:-1], pitch[1:]))   # never pitches back up
    # the 6DOF check is within the point-mass/rigid-body gap (tests/flight/test_point_mass.py)
    assert abs(s6["periapsis_alt_km"] - 650.0) < 25.0 and abs(s6["apoapsis_alt_km"] - 900.0) < 25.0


def test_the_written_vehicle_flies_what_steer_reported(poor_start):
    _, out, result = poor_start
    v = load_vehicle(out / "vehicle")
    assert run_flight(v, dof=3).summary["periapsis_alt_km"] == result["summary_3dof"]["periapsis_alt_km"]
    assert run_flight(v).summary["apoapsis_alt_km"] == result["summary_6dof"]["apoapsis_alt_km"]
    assert (out / "steering.csv").read_text() == (out / "vehicle" / "steering.csv").read_text()


def test_residuals_are_zero_only_on_target_and_within_limits():
    t = Target(700.0, 800.0, max_alpha_air_deg=20.0, max_qbar_alpha_Pa_deg=9000.0)
    s = {"status": "orbit", "periapsis_alt_km": 700.0, "apoapsis_alt_km": 800.0, "inclination_deg": 28.4,
         "max_alpha_air_deg": 19.0, "max_qbar_alpha_Pa_deg": 8000.0}
    assert np.all(residuals(s, t, [80.0, 40.0, 10.0]) == 0.0)
    assert residuals(dict(s, max_alpha_air_deg=25.0), t)[2] == pytest.approx(5.0)
    assert residuals(s, t, [40.0, 45.0])[-1] == pytest.approx(5.0)       # pitching up costs
    assert residuals(dict(s, status="impact"), t)[0] >= 1e3


def test_free_values_are_the_rows_after_the_vertical_rise_and_the_apoapsis_lead():
    p = Problem.of(load_vehicle())
    tab = p.params.core.guidance.steering_table
    times = p.params.core.data[tab.start:tab.start + tab.n][p.rows]
    assert list(times) == [20.0, 61.46, 63.46, 127.44, 140.0]
    assert p.lead_stages == [3]
    x = p.x0() + 1.0
    moved = p.apply(x)
    assert moved.events[2].ignition_value == pytest.approx(1.5)
    assert np.degrees(moved.core.data[p.pitch_index]) == pytest.approx(x[:5])
    assert p.params.events[2].ignition_value == 0.5      # the packed vehicle itself is untouched


@pytest.mark.parametrize("args", [["--periapsis-km", "900", "--apoapsis-km", "800"],
                                  ["--periapsis-km", "700", "--apoapsis-km", "800", "--knots-s", "33"],
                                  ["--periapsis-km", "700", "--apoapsis-km", "800", "--max-flights", "3"]])
def test_bad_input_is_one_line(tmp_path, capsys, args):
    assert main(["steer", *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "error" in err
