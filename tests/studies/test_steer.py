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


@pytest.mark.parametrize("args", [["trajectories/rcam"],                      # an aircraft has no pitch program
                                  ["--knots-s", "abc"], ["--knots-s", "20,nan"], ["--start-pitch-deg", "nan"],
                                  ["--start-pitch-deg", "120"]])
def test_what_steer_cannot_fly_is_one_line_naming_the_flag(tmp_path, capsys, args):
    assert main(["steer", "--periapsis-km", "650", "--apoapsis-km", "900", *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("bellerophon: error:")
    assert ("kind" if args[0].startswith("trajectories") else args[0]) in err
    assert not (tmp_path / "steer.json").exists()


@pytest.mark.parametrize("inclination, says", [("200", "[0, 180]"), ("-1", "[0, 180]"), ("nan", "[0, 180]"),
                                               ("5", "[28.5, 151.5]"), ("152", "[28.5, 151.5]")])
def test_an_inclination_outside_0_180_or_the_launch_sites_reach_is_refused(tmp_path, capsys, inclination, says):
    assert main(["steer", "--periapsis-km", "650", "--apoapsis-km", "900", "--inclination-deg", inclination,
                 "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--inclination-deg" in err and says in err


@pytest.mark.parametrize("args", [["--knots-s", "20,61.46,20"], ["--max-alpha-air-deg", "-1"],
                                  ["--max-alpha-air-deg", "nan"], ["--max-qbar-alpha-Pa-deg", "nan"],
                                  ["--max-qbar-alpha-Pa-deg", "inf"], ["--max-qbar-alpha-Pa-deg", "-5"]])
def test_duplicate_knots_and_limits_that_make_no_sense_are_refused(tmp_path, capsys, args):
    assert main(["steer", "--periapsis-km", "650", "--apoapsis-km", "900", *args, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and args[0] in err


@pytest.fixture(scope="module")
def unreachable(tmp_path_factory):
    """A target B1 cannot reach, with a small flight budget."""
    out = tmp_path_factory.mktemp("unreachable")
    import contextlib
    import io
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = main(["steer", "--periapsis-km", "5000", "--apoapsis-km", "6000", "--max-flights", "30",
                       "--out", str(out)])
    return status, stdout.getvalue(), stderr.getvalue(), json.loads((out / "steer.json").read_text())


def test_max_flights_counts_every_optimiser_flight_the_jacobians_included(unreachable):
    _, stdout, _, result = unreachable
    assert result["flights_3dof"] == 30
    assert stdout.startswith("stopped: the limit of 30 3DOF flights was reached (--max-flights) (30 3DOF flights")


def test_a_missed_target_exits_1_with_the_miss_in_one_line(unreachable):
    status, _, stderr, result = unreachable
    assert status == 1
    miss = [line for line in stderr.splitlines() if "missed the target" in line]
    assert len(miss) == 1 and "5000 x 6000 km" in miss[0] and "periapsis off by" in miss[0]
    assert result["miss"] == miss[0].split(": ", 1)[1]


def test_target_miss_holds_the_tolerance():
    from bellerophon.studies.steer import target_miss
    t = Target(650.0, 900.0, inclination_deg=30.0)
    s = {"status": "orbit", "periapsis_alt_km": 650.9, "apoapsis_alt_km": 899.2, "inclination_deg": 30.05}
    assert target_miss(s, t) is None
    assert "apoapsis off by +289.70 km" in target_miss(dict(s, apoapsis_alt_km=1189.7), t)
    assert "inclination off by" in target_miss(dict(s, inclination_deg=30.5), t)
    assert "impact" in target_miss(dict(s, status="impact"), t)


def _copy_b1(where):
    import shutil
    from pathlib import Path
    return Path(shutil.copytree(Path(__file__).parents[2] / "trajectories" / "b1", where))


def test_out_never_overwrites_a_vehicle_directory(tmp_path, capsys):
    b1 = _copy_b1(tmp_path / "b1")
    shipped = (b1 / "steering.csv").read_bytes()
    other = _copy_b1(tmp_path / "other")
    for out in (b1, other):
        assert main(["steer", str(b1), "--periapsis-km", "650", "--apoapsis-km", "900", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(out) in err and "--out" in err
        assert (out / "steering.csv").read_bytes() == shipped and not (out / "vehicle").exists()
        assert not (out / "steer.json").exists()


def test_out_never_deletes_the_input_vehicle(tmp_path, capsys):
    src = _copy_b1(tmp_path / "steer" / "vehicle")
    before = sorted(p.name for p in src.iterdir())
    assert main(["steer", str(src), "--periapsis-km", "650", "--apoapsis-km", "900",
                 "--out", str(tmp_path / "steer")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "vehicle/" in err
    assert sorted(p.name for p in src.iterdir()) == before
