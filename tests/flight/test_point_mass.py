"""The point-mass mode (``--dof 3``): the attitude follows the steering command.

The 3DOF flies the same vehicle files, Earth, atmosphere, propulsion, staging and events as the
6DOF; only the rotation is replaced by the command. Against the 6DOF it must agree to what the
attitude loop explains, and be converged in its own (much coarser) tick.

Why the orbits differ (B1, measured): the 6DOF flies the attitude that the autopilot achieves,
not the command. It lags the stage-1 pitch-over (0.2 deg below the command at 30 s, which
changes the gravity and steering losses), rolls through 36 deg of angle of attack in the
2 s RCS-only coast after stage 1 (the aerodynamically unstable upper stack; the 3DOF holds the
command there), and so starts stage 2 with a 7 deg attitude error that the autopilot removes in a few seconds, plus
TVC cosine losses. The 3DOF ends 4.5 km lower in periapsis and 11.6 km lower in apoapsis.
Stiffening every autopilot gain by 4x moves the 6DOF by under 1 km, so the gap is the
transients, not the tracking stiffness.
"""
import math

import numpy as np
import pytest

from bellerophon import load_vehicle, run_flight
from bellerophon.cli import main

RATES = ("simulation.point_mass_rate_powered_Hz", "simulation.point_mass_rate_coast_Hz")


@pytest.fixture(scope="module")
def flights():
    v = load_vehicle()
    return run_flight(v, history_dt=1.0), run_flight(v, history_dt=1.0, dof=3)


def test_point_mass_orbit_is_the_6dof_orbit_within_what_attitude_dynamics_explain(flights):
    six, three = flights[0].summary, flights[1].summary
    assert three["status"] == six["status"] == "orbit"
    assert abs(three["periapsis_alt_km"] - six["periapsis_alt_km"]) < 6.0
    assert abs(three["apoapsis_alt_km"] - six["apoapsis_alt_km"]) < 15.0
    assert abs(three["inclination_deg"] - six["inclination_deg"]) < 0.01
    for k in (1, 2, 3):        # the propulsion is the same model: the same delivered Isp and masses
        assert three[f"isp_stage{k}_s"] == pytest.approx(six[f"isp_stage{k}_s"], rel=2e-4)
        assert three[f"burnout_mass_stage{k}_kg"] == pytest.approx(six[f"burnout_mass_stage{k}_kg"], rel=1e-9)


def test_point_mass_attitude_is_the_command_and_the_nozzle_stays_centred(flights):
    h = flights[1].history.iloc[:-1]          # the last row is the final state, after the last tick
    assert np.allclose(h["pitch_deg"], h["pitch_cmd_deg"], atol=0.05)
    assert (h["attitude_error_deg"] == 0.0).all()
    assert (h["tvc_delta_deg"] == 0.0).all() and flights[1].summary["max_tvc_delta_deg"] == 0.0


def test_point_mass_is_converged_in_its_tick():
    v = load_vehicle()
    coarse = run_flight(v, dof=3).summary
    fine = run_flight(v.with_overrides({RATES[0]: 100.0, RATES[1]: 20.0}, origin="test"), dof=3).summary
    assert abs(coarse["periapsis_alt_km"] - fine["periapsis_alt_km"]) < 0.05
    assert abs(coarse["apoapsis_alt_km"] - fine["apoapsis_alt_km"]) < 0.05


def test_whole_atmosphere_alpha_sees_the_separation_coast(flights):
    """max_alpha_deg filters qbar > 50 Pa; max_alpha_air_deg does not: the 2 s RCS coast after
    stage 1 (qbar ~ 20 Pa) is where B1's 6DOF angle of attack peaks."""
    s, h = flights[0].summary, flights[0].history
    assert s["max_alpha_air_deg"] > s["max_alpha_deg"] + 10.0
    coast = h[(h.t_s > 61.5) & (h.t_s < 63.5)]
    assert coast["alpha_deg"].max() == pytest.approx(s["max_alpha_air_deg"], abs=5.0)
    assert s["max_qbar_alpha_Pa_deg"] >= (h["qbar_Pa"] * h["alpha_deg"]).max() * (1 - 1e-9) - 1e-6
    assert math.isfinite(s["max_qbar_alpha_Pa_deg"]) and s["max_qbar_alpha_Pa_deg"] > 0


def test_dof_flag(tmp_path, capsys):
    assert main(["nominal", "--dof", "3", "--no-plot", "--out", str(tmp_path)]) == 0
    assert "3DOF point mass" in capsys.readouterr().out
    assert main(["nominal", "--dof", "4", "--out", str(tmp_path)]) == 2
    assert "--dof: 3 (point mass) or 6 (rigid body), got '4'" in capsys.readouterr().err
    from bellerophon.errors import InputError
    with pytest.raises(InputError):
        run_flight(load_vehicle(), dof=5)
