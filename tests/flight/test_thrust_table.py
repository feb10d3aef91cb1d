"""A stage may give its thrust as a table: the table's shape is kept, its integral is the propellant."""
import shutil

import numpy as np
import pytest

from bellerophon.constants import G0
from bellerophon.params import pack
from bellerophon.flight.simulate import run_flight
from bellerophon.vehicle import DEFAULT_VEHICLE_DIR, load_vehicle


def _with_table(tmp_path, rows):
    d = tmp_path / "veh"
    shutil.copytree(DEFAULT_VEHICLE_DIR, d)
    (d / "thrust_stage1.csv").write_text("t_s,thrust_vac_kN\n" + "\n".join(f"{t},{f}" for t, f in rows) + "\n")
    toml = (d / "vehicle.toml").read_text().replace('thrust_vac_kN = 6.3 ', 'thrust_table = "thrust_stage1.csv"', 1)
    (d / "vehicle.toml").write_text(toml)
    return load_vehicle(d)


def _mdot(p, k=1):
    """(t since ignition, mass flow) of stage k's mass-flow table, read from the flight's pool."""
    tab = p.stages[k - 1].motor.mdot_table
    return p.core.data[tab.start:tab.start + tab.n], p.core.data[tab.start + tab.n:tab.start + 2 * tab.n]


def test_flat_table_flies_like_the_constant_thrust_motor(tmp_path):
    burn = 141.0 / (6300.0 / (280.0 * G0))
    table = _with_table(tmp_path, [(0.0, 6.3), (burn, 6.3)])
    a = run_flight(load_vehicle()).summary
    b = run_flight(table).summary
    for key in ("periapsis_alt_km", "apoapsis_alt_km", "burnout_time_stage1_s", "isp_stage1_s"):
        assert b[key] == pytest.approx(a[key], rel=1e-9), key


def test_table_shape_is_normalised_to_the_loaded_propellant(tmp_path):
    # a regressive grain: 8 kN falling to 4 kN over 40 s; scaled so that the integral of mdot is 141 kg
    v = _with_table(tmp_path, [(0.0, 8.0), (40.0, 4.0)])
    t, mdot = _mdot(pack(v))
    assert np.trapezoid(mdot, t) == pytest.approx(141.0, rel=1e-12)
    assert mdot[0] / mdot[-1] == pytest.approx(2.0, rel=1e-12)
    s = run_flight(v).summary
    assert s["burnout_time_stage1_s"] == pytest.approx(40.0, abs=1e-9)
    assert s["burnout_mass_stage1_kg"] == pytest.approx(71.46, abs=1e-6)


def test_burn_rate_scale_keeps_total_impulse(tmp_path):
    v = load_vehicle().with_overrides({"stage1.burn_rate_scale": 1.03})
    p = pack(v)
    t, mdot = _mdot(p)
    assert p.stages[0].motor.burn_time == pytest.approx(141.0 / (6300.0 / (280.0 * G0)) / 1.03, rel=1e-12)
    assert np.trapezoid(mdot, t) == pytest.approx(141.0, rel=1e-12)
