"""Aircraft fuel burn (the optional [fuel] table, docs/model.md §16.3): the mass falls by TSFC · T or
PSFC · P, checked against the closed forms of constant thrust and constant shaft power; the engines
stop when the usable fuel is gone; bad [fuel] input is one line naming the key."""
import shutil
from pathlib import Path

import numpy as np
import pytest

from bellerophon.cli import main
from bellerophon.flight.simulate import run_flight
from bellerophon.vehicle import load_vehicle

ROOT = Path(__file__).resolve().parents[2] / "trajectories"


def _case(tmp_path, name, base, fuel_lines):
    """A copy of trajectories/<name>, with <name>/<base> plus a [fuel] table as fuel.toml."""
    shutil.copytree(ROOT / name, tmp_path / name)
    path = tmp_path / name / "fuel.toml"
    path.write_text((ROOT / name / base).read_text() + "\n[fuel]\n" + "".join(line + "\n" for line in fuel_lines))
    return path


def test_constant_thrust_burns_tsfc_times_thrust_times_time(tmp_path):
    """747 (constant-thrust engines at the trim throttle, held): fuel used = TSFC · T · t exactly,
    the mass falls linearly, and the flight differs from the constant-mass one only through m."""
    tsfc = 17.0e-6                                     # kg/(N s): 17 g/(kN s), a high-bypass turbofan's
    path = _case(tmp_path, "b747", "vehicle.toml", ["fuel_kg = 50000.0", "tsfc_g_per_kN_s = 17.0"])
    flown = run_flight(load_vehicle(path), history_dt=1.0)
    s, h = flown.summary, flown.history
    thrust = h["thrust_N"].to_numpy()
    assert np.ptp(thrust) == 0.0
    # 6 000 RK4 steps each subtract 0.08 kg from 2.9e5 kg: their rounding adds up to ~1e-7 kg
    assert s["fuel_used_kg"] == pytest.approx(tsfc * thrust[0] * s["flight_time_s"], rel=1e-9)
    assert s["final_mass_kg"] == pytest.approx(h["mass_kg"].iloc[0] - s["fuel_used_kg"], rel=1e-15)
    assert np.allclose(np.diff(h["mass_kg"]), -tsfc * thrust[0], rtol=1e-9)
    assert np.allclose(h["fuel_flow_kg_per_s"], tsfc * thrust[0], rtol=1e-15, atol=0.0)
    plain = run_flight(load_vehicle(ROOT / "b747"), history_dt=1.0)
    assert plain.summary["fuel_used_kg"] == 0.0 and np.ptp(plain.history["mass_kg"]) == 0.0
    lighter = h["alt_m"].iloc[-1] - plain.history["alt_m"].iloc[-1]
    assert lighter > 0.0                               # 0.4 % lighter after 120 s: it climbs


def test_engines_stop_when_the_usable_fuel_is_gone(tmp_path):
    """747 with 150 kg of fuel: it runs out at t = fuel/(TSFC T) ≈ 38 s; from then the thrust and the
    fuel flow are 0 and the mass stays at the dry mass (to one tick's burn)."""
    path = _case(tmp_path, "b747", "vehicle.toml", ["fuel_kg = 150.0", "tsfc_g_per_kN_s = 17.0"])
    flown = run_flight(load_vehicle(path), history_dt=0.02)
    s, h = flown.summary, flown.history
    thrust0 = h["thrust_N"].iloc[0]
    t_out = 150.0 / (17.0e-6 * thrust0)
    assert 30.0 < t_out < 50.0
    after = h[h["t_s"] > t_out + 0.02]
    assert (after["thrust_N"] == 0.0).all() and (after["fuel_flow_kg_per_s"] == 0.0).all()
    assert (h[h["t_s"] < t_out - 0.02]["thrust_N"] == thrust0).all()
    per_tick = 17.0e-6 * thrust0 * 0.02
    assert abs(s["fuel_used_kg"] - 150.0) <= per_tick
    assert np.ptp(after["mass_kg"]) == 0.0


def test_propellers_burn_psfc_times_shaft_power(tmp_path):
    """Beech 99 top-speed case (full throttle from 1 s, 5 000 ft: below the flat-rating altitude, so
    P = P_max per engine): between 10 s and the end the mass falls by 2 · PSFC · P_max · Δt."""
    psfc = 0.36 / 3.6e6                                 # kg/J: 0.36 kg/(kW h), a PT6A's order
    path = _case(tmp_path, "beech99", "top_speed.toml", ["fuel_kg = 1000.0", "psfc_kg_per_kW_h = 0.36"])
    vehicle = load_vehicle(path)
    h = run_flight(vehicle, history_dt=1.0).history
    late = h[h["t_s"] >= 10.0]
    power = vehicle.data["propeller1"]["power_max_kW"] * 1e3
    burned = late["mass_kg"].iloc[0] - late["mass_kg"].iloc[-1]
    assert burned == pytest.approx(2.0 * psfc * power * (late["t_s"].iloc[-1] - 10.0), rel=1e-9)


@pytest.mark.parametrize("case, lines, key", [
    ("beech99", ["fuel_kg = 500.0", "psfc_kg_per_kW_h = 0.36", "tsfc_g_per_kN_s = 17.0"], "fuel.tsfc_g_per_kN_s"),
    ("beech99", ["fuel_kg = 500.0"], "fuel.psfc_kg_per_kW_h"),
    ("b747", ["fuel_kg = 500.0"], "fuel.tsfc_g_per_kN_s"),
    ("b747", ["fuel_kg = 1e6", "tsfc_g_per_kN_s = 17.0"], "fuel.fuel_kg"),
    ("b747", ["fuel_kg = 500.0", "tsfc_g_per_kN_s = -1.0"], "fuel.tsfc_g_per_kN_s"),
    ("b747", ["tsfc_g_per_kN_s = 17.0"], "fuel.fuel_kg"),
])
def test_bad_fuel_input_is_one_line_naming_the_key(tmp_path, capsys, case, lines, key):
    path = _case(tmp_path, case, "vehicle.toml", lines)
    assert main(["nominal", str(path), "--out", str(tmp_path / "out"), "--no-plot"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err and "fuel.toml" in err
