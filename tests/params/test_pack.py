"""pack(vehicle) field by field against trajectories/b1/vehicle.toml, converted to SI by hand.

The expected values are the numbers of the shipped vehicle file and its CSV tables (read here
with pandas), converted with the factors written in this file (deg -> rad by math.radians,
km -> m by 1e3, kN -> N by 1e3), not with bellerophon.units; the mass bookkeeping follows
docs/model.md §6.1/§11.2: configuration k carries the payload, the fairing until the separation
of stage ``fairing.jettison_stage_count`` and every stage from k up.
"""
import math

import numba
import numpy as np
import pandas as pd
import pytest

from bellerophon.constants import G0
from bellerophon.core.atmosphere import MODELS
from bellerophon.core.earth import GRAVITY_MODELS
from bellerophon.core.guidance import HEADING_LAUNCH_PLANE, HEADING_LOCAL
from bellerophon.core.state import MASS, N_STATE_LAUNCHER, Q_B2I, R_ECI, TVC_Y, V_ECI, W_BI_B
from bellerophon.core.table import Table
from bellerophon.params import pack
from bellerophon.params.types import Aero, FlightCore, GainSet, MassProps, Motor, Stage, Tvc
from bellerophon.vehicle import DEFAULT_VEHICLE_DIR, load_vehicle

DEG = math.radians
PAYLOAD, FAIRING = 1.0, 1.0
PROPELLANT = (141.0, 36.0, 8.0)
INERT = (17.2, 5.3, 2.96)
ISP = (280.0, 290.0, 292.0)
THRUST_VAC = (6300.0, 1600.0, 400.0)
EXIT_AREA = (0.0707, 0.0452, 0.0201)
THRUST_STATION = (3.50, 1.85, 1.00)
CG = ((2.375, 1.685), (1.319, 0.993), (0.747, 0.609))
INERTIA = (((3.344, 114.44, 114.44), (1.130, 46.48, 46.48)), ((0.597, 7.031, 7.031), (0.190, 3.214, 3.214)),
           ((0.075, 0.428, 0.428), (0.027, 0.219, 0.219)))
GEOMETRY = ((0.0, 3.80, 0.35), (0.25, 1.75, 0.30), (0.25, 0.85, 0.22))     # nose station, length, diameter
GAINS = ((3.0, 8.0, 0.8, 1.125), (3.0, 10.0, 1.0, 1.125), (4.0, 25.0, 2.5, 2.0))


def _csv(name):
    return pd.read_csv(DEFAULT_VEHICLE_DIR / name, comment="#")


def _col(p, tab, c):
    return p.core.data[tab.start + c * tab.n:tab.start + (c + 1) * tab.n]


@pytest.fixture(scope="module")
def p():
    return pack(load_vehicle())


def test_types_and_one_pool(p):
    """Every compiled input is a NamedTuple of floats, ints, bools, tuples of floats and Tables;
    the pool is one C-contiguous float64 array, and the tables tile it without overlap."""
    assert isinstance(p.core, FlightCore) and len(p.stages) == 3
    data = p.core.data
    assert isinstance(data, np.ndarray) and data.dtype == np.float64 and data.ndim == 1 and data.flags.c_contiguous
    tables = [p.core.env.wind_table, p.core.guidance.steering_table]
    for s in p.stages:
        assert isinstance(s, Stage) and isinstance(s.motor, Motor) and isinstance(s.mass, MassProps)
        assert isinstance(s.aero, Aero) and isinstance(s.tvc, Tvc) and isinstance(s.autopilot, GainSet)
        tables += [s.motor.mdot_table, s.aero.aero_table]
    for model in [m for s in p.stages for m in s] + [p.core.env, p.core.guidance, p.core.rcs, p.core.rcs.gains]:
        for name, v in zip(model._fields, model):
            ok = isinstance(v, (Table, GainSet)) or type(v) in (float, int, bool) or (
                isinstance(v, tuple) and all(type(e) is float for e in v))
            assert ok, f"{type(model).__name__}.{name}: {type(v).__name__}"
    widths = [3, 3] + [2, 5] * 3
    spans = sorted((t.start, t.start + w * t.n) for t, w in zip(tables, widths))
    assert all(type(t.start) is int and type(t.n) is int for t in tables)
    assert spans[0][0] == 0 and spans[-1][1] == data.size
    assert all(a[1] == b[0] for a, b in zip(spans, spans[1:]))
    # numba types: one type for every stage, whatever its table lengths
    assert len({numba.typeof(s) for s in p.stages}) == 1


@pytest.mark.parametrize("k", [1, 2, 3])
def test_motor(p, k):
    m = p.stages[k - 1].motor
    i = k - 1
    assert m.isp_vac == ISP[i] and m.nozzle_exit_area == EXIT_AREA[i] and m.thrust_station == THRUST_STATION[i]
    assert (m.thrust_offset_y, m.thrust_offset_z, m.thrust_misalignment_y, m.thrust_misalignment_z) == (0.0,) * 4
    mdot = THRUST_VAC[i] / (ISP[i] * G0)
    t, flow = _col(p, m.mdot_table, 0), _col(p, m.mdot_table, 1)
    assert m.mdot_table.n == 2 and t[0] == 0.0
    np.testing.assert_allclose(flow, mdot, rtol=1e-14)
    assert m.burn_time == t[-1] == pytest.approx(PROPELLANT[i] / mdot, rel=1e-14)
    assert np.trapezoid(flow, t) == pytest.approx(PROPELLANT[i], rel=1e-12)


def test_mass_properties(p):
    """m_full(1) = payload + fairing + all stages = 212.46 kg; configuration 2 has lost stage 1
    and the fairing (jettison_stage_count = 1): 53.26 kg; configuration 3: 11.96 kg;
    m_empty = m_full − propellant. CG stations and principal inertias as in the file."""
    stacks = [sum(PROPELLANT[j] + INERT[j] for j in range(i, 3)) for i in range(3)]
    expected_full = [PAYLOAD + FAIRING + stacks[0], PAYLOAD + stacks[1], PAYLOAD + stacks[2]]
    assert expected_full == pytest.approx([212.46, 53.26, 11.96], abs=1e-12)
    for i, s in enumerate(p.stages):
        mp = s.mass
        assert mp.m_full == pytest.approx(expected_full[i], abs=1e-12)
        assert mp.m_empty == pytest.approx(expected_full[i] - PROPELLANT[i], abs=1e-12)
        assert (mp.cg_full_station, mp.cg_empty_station) == CG[i]
        assert (mp.inertia_full, mp.inertia_empty) == INERTIA[i]
        assert (mp.cg_offset_y, mp.cg_offset_z) == (0.0, 0.0)
    assert p.x0[MASS] == p.stages[0].mass.m_full


def test_aero_tvc_autopilot(p):
    aero_csv = _csv("aero.csv")
    for i, s in enumerate(p.stages):
        a = s.aero
        assert (a.nose_station, a.length, a.diameter) == GEOMETRY[i]
        assert a.ref_area == pytest.approx(math.pi * GEOMETRY[i][2] ** 2 / 4.0, rel=1e-15)
        assert (a.ca_scale, a.cn_alpha_scale, a.cp_shift) == (1.0, 1.0, 0.0)
        assert (a.pitch_damping, a.roll_damping) == (-20.0, -0.05)
        assert a.aero_table.n == len(aero_csv)
        for c, name in enumerate(["mach", "ca_power_off_coeff", "ca_base_coeff", "cn_alpha_per_rad", "cp_ratio"]):
            np.testing.assert_array_equal(_col(p, a.aero_table, c), aero_csv[name].to_numpy())
        t = s.tvc
        assert t.limit == DEG(10.0) and t.rate_limit == DEG(60.0) and t.time_constant == 0.05
        assert (t.bias_y, t.bias_z, t.gain_scale) == (0.0, 0.0, 1.0)
        assert tuple(s.autopilot) == GAINS[i]


def test_environment_guidance_rcs(p):
    env = p.core.env
    assert env.greenwich_angle == 0.0 and env.density_scale == 1.0
    assert env.atmosphere_model == MODELS["ussa1976"] and env.gravity_model == GRAVITY_MODELS["point"]
    assert env.aero_off_alt == 150.0e3
    assert env.jet_damping is True and env.mdot_momentum_term is False
    assert (env.wind_north_offset, env.wind_east_offset) == (0.0, 0.0)
    wind = _csv("wind.csv")
    for c, name in enumerate(["alt_m", "wind_north_m_per_s", "wind_east_m_per_s"]):
        np.testing.assert_array_equal(_col(p, env.wind_table, c), wind[name].to_numpy())

    g = p.core.guidance
    steer = _csv("steering.csv")
    assert g.steering_table.n == len(steer) == 7
    np.testing.assert_array_equal(_col(p, g.steering_table, 0), steer["t_s"].to_numpy())
    np.testing.assert_array_equal(_col(p, g.steering_table, 1), [DEG(v) for v in steer["pitch_deg"]])
    np.testing.assert_array_equal(_col(p, g.steering_table, 2), [DEG(v) for v in steer["azimuth_deg"]])
    assert g.heading_reference == HEADING_LAUNCH_PLANE
    # the launch plane contains the release point and the initial azimuth (due east: the plane's
    # normal is perpendicular to r0 and to the local east)
    n = np.array(g.plane_normal_eci)
    r0 = p.x0[R_ECI:R_ECI + 3]
    lat, lon = DEG(28.5), DEG(-80.6)
    east_eci = np.array([-math.sin(lon), math.cos(lon), 0.0])      # θ_0 = 0: ECI = ECEF at t = 0
    assert np.linalg.norm(n) == pytest.approx(1.0, abs=1e-15)
    assert abs(n @ r0) < 1e-9 * np.linalg.norm(r0) and abs(n @ east_eci) < 1e-12
    assert np.cross(r0, east_eci) @ n > 0.0

    assert p.core.rcs.torque_max == 0.5
    assert tuple(p.core.rcs.gains) == (2.0, 0.5, 0.05, 0.5)
    assert p.core.loss_of_control == DEG(60.0)


def test_sequence_and_initial_state(p):
    assert [(e.ignition_mode, e.ignition_value, e.separation_delay) for e in p.events] == [
        ("release", 0.0, 0.0), ("delay", 2.0, 0.0), ("apoapsis", 0.5, 0.0)]
    assert p.tick_powered == 1.0 / 50.0 and p.tick_coast == 1.0 / 20.0 and p.tick_vacuum_coast == 1.0 / 10.0
    assert p.steps_per_tick == 1
    assert p.max_flight_time == 3000.0 and p.orbit_min_periapsis_alt == 100.0e3
    x0 = p.x0
    assert x0.shape == (N_STATE_LAUNCHER,) and x0.dtype == np.float64
    # at 30 km over 28.5° N, 80.6° W (WGS84, written out here), at rest relative to the calm air
    a, f = 6378137.0, 1.0 / 298.257223563
    e2 = f * (2.0 - f)
    lat, lon, h = DEG(28.5), DEG(-80.6), 30.0e3
    nn = a / math.sqrt(1.0 - e2 * math.sin(lat) ** 2)
    r = np.array([(nn + h) * math.cos(lat) * math.cos(lon), (nn + h) * math.cos(lat) * math.sin(lon),
                  (nn * (1.0 - e2) + h) * math.sin(lat)])
    np.testing.assert_allclose(x0[R_ECI:R_ECI + 3], r, rtol=0.0, atol=1e-6)
    np.testing.assert_allclose(x0[V_ECI:V_ECI + 3], np.cross((0.0, 0.0, 7.292115e-5), r), rtol=0.0, atol=1e-9)
    # vertical: body x along the geodetic up
    q = x0[Q_B2I:Q_B2I + 4]
    x_b = np.array([1 - 2 * (q[2] ** 2 + q[3] ** 2), 2 * (q[1] * q[2] + q[0] * q[3]), 2 * (q[1] * q[3] - q[0] * q[2])])
    up = np.array([math.cos(lat) * math.cos(lon), math.cos(lat) * math.sin(lon), math.sin(lat)])
    assert np.linalg.norm(x_b - up) < 1e-12
    assert np.linalg.norm(x0[W_BI_B:W_BI_B + 3]) == pytest.approx(7.292115e-5, rel=1e-9)   # the Earth's rate
    assert x0[TVC_Y] == 0.0 and x0[TVC_Y + 1] == 0.0


def test_overrides_reach_the_fields():
    """A --set-style override arrives in SI in its field; a derived field follows it."""
    base = pack(load_vehicle())
    v = load_vehicle().with_overrides({
        "stage1.isp_vac_s": 285.0, "stage1.thrust_misalignment_y_deg": 0.3, "stage2.tvc.limit_deg": 6.0,
        "stage3.mass_properties.inertia_scale": 1.1, "environment.aero_off_alt_km": 120.0,
        "launch.greenwich_angle_deg": 15.0, "guidance.heading_reference_mode": "local",
        "stage2.autopilot.reaching_rad_per_s2": 12.0, "rcs.torque_max_N_m": 0.8,
        "simulation.jet_damping_mode": "off", "stage1.burn_rate_scale": 1.03})
    p = pack(v)
    m = p.stages[0].motor
    assert m.isp_vac == 285.0
    assert m.thrust_misalignment_y == DEG(0.3) and m.thrust_misalignment_z == 0.0
    mdot = 6300.0 / (285.0 * G0) * 1.03
    assert _col(p, m.mdot_table, 1)[0] == pytest.approx(mdot, rel=1e-14)
    assert m.burn_time == pytest.approx(141.0 / mdot, rel=1e-14)
    assert p.stages[1].tvc.limit == DEG(6.0) and p.stages[0].tvc.limit == DEG(10.0)
    assert p.stages[2].mass.inertia_full == pytest.approx(tuple(1.1 * v for v in INERTIA[2][0]), rel=1e-15)
    assert p.stages[2].mass.inertia_empty == pytest.approx(tuple(1.1 * v for v in INERTIA[2][1]), rel=1e-15)
    assert p.core.env.aero_off_alt == 120.0e3 and p.core.env.greenwich_angle == DEG(15.0)
    assert p.core.env.jet_damping is False
    assert p.core.guidance.heading_reference == HEADING_LOCAL
    assert p.stages[1].autopilot.reaching == 12.0 and p.core.rcs.torque_max == 0.8
    # untouched fields are unchanged, and the types stay those of the unmodified vehicle
    assert p.stages[1].motor == base.stages[1].motor
    assert numba.typeof(p.stages[0]) == numba.typeof(base.stages[0]) and numba.typeof(p.core) == numba.typeof(base.core)
