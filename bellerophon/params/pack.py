"""The one bridge from the Python side to the compiled core: Vehicle -> the NamedTuples of
:mod:`bellerophon.params.types` (SI floats, integers and one table pool).

Every unit conversion of vehicle values happens here, through :func:`bellerophon.units.to_si`,
so a field carries its file key's name without the unit suffix.
"""
import math

import numpy as np

from bellerophon.constants import G0, OMEGA_EARTH, R_EQUATORIAL
from bellerophon.core import earth, vec
from bellerophon.core.atmosphere import MODELS as ATMOSPHERE_MODELS
from bellerophon.core.guidance import (HEADING_LAUNCH_PLANE, HEADING_LOCAL, STEER_COAST_APOAPSIS, STEER_INSERTION,
                                       STEER_PITCH_PROGRAM)
from bellerophon.core.state import MASS, N_STATE_LAUNCHER, Q_B2I, R_ECI, V_ECI, W_BI_B
from bellerophon.core.table import Table
from bellerophon.units import to_si

from .types import (Aero, Environment, FlightCore, FlightParams, GainSet, Guidance, MassProps, Motor,
                    Rcs, SpentBody, Stage, StageEvents, Steering, Tvc)


def si_section(section):
    """{key_with_suffix: value} -> {key_without_suffix: SI value} for one TOML table
    (:func:`bellerophon.units.to_si`)."""
    return dict(to_si(k, v) for k, v in section.items() if not isinstance(v, dict))


class Pool:
    """Collects every table of a flight into one float64 array; each table becomes a Table."""

    def __init__(self):
        self.parts, self.size = [], 0

    def add(self, *columns):
        """Columns of equal length (the abscissa first) -> Table."""
        cols = [np.asarray(c, dtype=np.float64).ravel() for c in columns]
        n = len(cols[0])
        tab = Table(self.size, n)
        self.parts += cols
        self.size += n * len(cols)
        return tab

    def array(self):
        return np.concatenate(self.parts)


def _gains(section):
    return GainSet(surface_gain=section["surface_gain"], reaching=section["reaching"],
                   boundary_layer=section["boundary_layer"], integral_gain=section["integral_gain"])


def _vec3(values):
    return tuple(float(v) for v in values)


def _mdot_table(stage, thrust_table, burn_rate_scale):
    """Mass-flow table (t since ignition [s], mdot [kg/s]) whose integral is the loaded propellant."""
    isp_g0 = stage["isp_vac"] * G0
    if thrust_table is None:
        mdot = stage["thrust_vac"] / isp_g0
        t = np.array([0.0, stage["propellant_mass"] / mdot])
        flow = np.array([mdot, mdot])
    else:
        t = np.asarray(thrust_table["t_s"], dtype=float) - thrust_table["t_s"][0]
        flow = np.asarray(thrust_table["thrust_vac_kN"], dtype=float) * 1e3 / isp_g0
        flow = flow * stage["propellant_mass"] / np.trapezoid(flow, t)
    return t / burn_rate_scale, flow * burn_rate_scale


def _stage(vehicle, k, pool):
    raw = vehicle.data[f"stage{k}"]
    s, mp, aero, tvc, ap = (si_section(raw), si_section(raw["mass_properties"]), si_section(raw["aero"]), si_section(raw["tvc"]),
                           si_section(raw["autopilot"]))
    d = vehicle.data
    upper = sum(d[f"stage{j}"]["propellant_mass_kg"] + d[f"stage{j}"]["inert_mass_kg"]
                for j in range(k, vehicle.n_stages + 1))           # kg are SI
    fairing = d["fairing"]["mass_kg"] if k <= d["fairing"]["jettison_stage_count"] else 0.0
    m_full = d["payload"]["mass_kg"] + fairing + upper
    table = vehicle.table(f"stage{k}.thrust_table") if "thrust_table" in raw else None
    mdot_t, mdot = _mdot_table(s, table, s["burn_rate_scale"])
    at = vehicle.table(f"stage{k}.aero.aero_table")
    motor = Motor(
        isp_vac=s["isp_vac"], nozzle_exit_area=s["nozzle_exit_area"], mdot_table=pool.add(mdot_t, mdot),
        burn_time=float(mdot_t[-1]), thrust_station=s["thrust_station"], thrust_offset_y=s["thrust_offset_y"],
        thrust_offset_z=s["thrust_offset_z"], thrust_misalignment_y=s["thrust_misalignment_y"],
        thrust_misalignment_z=s["thrust_misalignment_z"])
    mass = MassProps(
        m_full=m_full, m_empty=m_full - s["propellant_mass"],
        cg_full_station=mp["cg_full_station"], cg_empty_station=mp["cg_empty_station"],
        inertia_full=_vec3(np.multiply(mp["inertia_full"], mp["inertia_scale"])),
        inertia_empty=_vec3(np.multiply(mp["inertia_empty"], mp["inertia_scale"])),
        cg_offset_y=mp["cg_offset_y"], cg_offset_z=mp["cg_offset_z"],
        ixz_full=mp.get("ixz_full", 0.0) * mp["inertia_scale"], ixz_empty=mp.get("ixz_empty", 0.0) * mp["inertia_scale"])
    aero_model = Aero(
        length=mp["length"], nose_station=mp["nose_station"], diameter=mp["diameter"],
        ref_area=math.pi * mp["diameter"] ** 2 / 4.0,
        aero_table=pool.add(at["mach"], at["ca_power_off_coeff"], at["ca_base_coeff"], at["cn_alpha_per_rad"],
                            at["cp_ratio"]),
        ca_scale=aero["ca_scale"], cn_alpha_scale=aero["cn_alpha_scale"], cp_shift=aero["cp_shift"],
        pitch_damping=aero["pitch_damping"], roll_damping=aero["roll_damping"])
    nozzle = Tvc(limit=tvc["limit"], time_constant=tvc["time_constant"], rate_limit=tvc["rate_limit"],
                 bias_y=tvc["bias_y"], bias_z=tvc["bias_z"], gain_scale=tvc["gain_scale"])
    mode = STEER_PITCH_PROGRAM
    if raw.get("steering_mode", "pitch_program") == "linear_tangent":
        mode = STEER_INSERTION if raw["steering_aim_mode"] == "insertion" else STEER_COAST_APOAPSIS
    return Stage(motor=motor, mass=mass, aero=aero_model, tvc=nozzle, autopilot=_gains(ap), steering=Steering(mode))


def _initial_state(launch, env, wind, mass):
    """State at release: at rest relative to the air at release altitude (the gondola drifts with
    the wind), attitude from the release Euler angles + errors, body rates relative to NED."""
    lat, lon, h, theta = launch["lat"], launch["lon"], launch["alt"], env.greenwich_angle
    r_ecef = earth.geodetic_to_ecef(lat, lon, h)
    c_e2n = earth.dcm_ecef2ned(lat, lon)
    wind_n = (float(np.interp(h, wind["alt_m"], wind["wind_north_m_per_s"])) + env.wind_north_offset,
              float(np.interp(h, wind["alt_m"], wind["wind_east_m_per_s"])) + env.wind_east_offset, 0.0)
    v_ecef = vec.mat_t_vec(c_e2n, wind_n)
    c_i2n = vec.mat_mul(c_e2n, earth.dcm_eci2ecef(theta))
    c_n2b = vec.dcm_from_euler321(launch["roll"] + launch["attitude_error_roll"],
                                  launch["pitch"] + launch["attitude_error_pitch"],
                                  launch["azimuth"] + launch["attitude_error_yaw"])
    w_ni_n = vec.add3(earth.transport_rate_ned(lat, h, wind_n[0], wind_n[1]),
                      vec.mat_vec(c_e2n, (0.0, 0.0, OMEGA_EARTH)))
    w_bi_b = vec.add3((launch["rate_roll"], launch["rate_pitch"], launch["rate_yaw"]),
                      vec.mat_vec(c_n2b, w_ni_n))
    x = np.zeros(N_STATE_LAUNCHER)
    x[R_ECI:R_ECI + 3] = earth.ecef_to_eci_position(r_ecef, theta)
    x[V_ECI:V_ECI + 3] = earth.eci_velocity(r_ecef, v_ecef, theta)
    x[Q_B2I:Q_B2I + 4] = vec.quat_from_dcm(vec.mat_mul(c_n2b, c_i2n))
    x[W_BI_B:W_BI_B + 3] = w_bi_b
    x[MASS] = mass
    return x, c_i2n


def _spent_bodies(vehicle):
    """The bodies that separate (docs/model.md §6.3): stage k < n with its inert mass at the
    separation of stage k, and the fairing with its mass at that of ``fairing.jettison_stage_count``."""
    d = vehicle.data

    def body(name, k, section, mass_key, area_key, coeff_key):
        return SpentBody(name=name, separation_stage=int(k), mass=float(to_si(mass_key, section[mass_key])[1]),
                         drag_area=float(to_si(area_key, section[area_key])[1]),
                         drag_coeff=float(section[coeff_key]))
    bodies = [body(f"stage{k}", k, d[f"stage{k}"], "inert_mass_kg", "spent_drag_area_m2", "spent_drag_coeff")
              for k in range(1, vehicle.n_stages)]
    bodies.append(body("fairing", d["fairing"]["jettison_stage_count"], d["fairing"], "mass_kg", "drag_area_m2",
                       "drag_coeff"))
    return tuple(bodies)


def wind_table(vehicle, pool):
    """The vehicle's wind table added to ``pool``: (Table, {column: SI array}) (every kind)."""
    wind = vehicle.table("environment.wind_table")
    si = {k: to_si(k, np.asarray(wind[k], dtype=np.float64))[1]
          for k in ("alt_m", "wind_north_m_per_s", "wind_east_m_per_s")}
    return pool.add(si["alt_m"], si["wind_north_m_per_s"], si["wind_east_m_per_s"]), si


def pack(vehicle):
    """Vehicle -> FlightParams (SI, compiled-layer types)."""
    d = vehicle.data
    launch, env_raw, sim, rcs = si_section(d["launch"]), si_section(d["environment"]), si_section(d["simulation"]), si_section(d["rcs"])
    pool = Pool()
    wind, wind_si = wind_table(vehicle, pool)
    env = Environment(
        greenwich_angle=launch["greenwich_angle"], atmosphere_model=ATMOSPHERE_MODELS[env_raw["atmosphere_model"]],
        density_scale=env_raw["density_scale"], gravity_model=earth.GRAVITY_MODELS[env_raw["gravity_model"]],
        wind_table=wind, wind_north_offset=env_raw["wind_north_offset"], wind_east_offset=env_raw["wind_east_offset"],
        aero_off_alt=env_raw["aero_off_alt"], jet_damping=sim["jet_damping_mode"] == "on",
        mdot_momentum_term=sim["mdot_momentum_term_mode"] == "mathworks",
    )
    stages = tuple(_stage(vehicle, k, pool) for k in range(1, vehicle.n_stages + 1))
    stages = tuple(s._replace(steering=s.steering._replace(
        next_delta_v=nxt.motor.isp_vac * G0 * math.log(nxt.mass.m_full / nxt.mass.m_empty)))
        for s, nxt in zip(stages, stages[1:])) + stages[-1:]
    x0, c_i2n = _initial_state(launch, env, wind_si, stages[0].mass.m_full)
    steer = vehicle.table("guidance.steering_table")
    steer_pitch = np.radians(np.asarray(steer["pitch_deg"], dtype=np.float64))
    steer_yaw = np.radians(np.asarray(steer["azimuth_deg"], dtype=np.float64))
    az0 = float(steer_yaw[0])
    r0 = x0[R_ECI:R_ECI + 3]
    downrange_eci = vec.mat_t_vec(c_i2n, (math.cos(az0), math.sin(az0), 0.0))
    normal = np.cross(r0, downrange_eci)
    guide = si_section(d["guidance"])
    guidance = Guidance(
        steering_table=pool.add(steer["t_s"], steer_pitch, steer_yaw),
        heading_reference=HEADING_LOCAL if d["guidance"]["heading_reference_mode"] == "local" else HEADING_LAUNCH_PLANE,
        plane_normal_eci=_vec3(normal / np.linalg.norm(normal)),
        target_radius=R_EQUATORIAL + guide.get("target_alt", 0.0), freeze_time=guide.get("freeze_time", 0.0),
        solution_period=1.0 / guide.get("solution_rate", math.inf))
    core = FlightCore(env=env, guidance=guidance, rcs=Rcs(torque_max=rcs["torque_max"], gains=_gains(rcs)),
                      loss_of_control=sim["loss_of_control"], data=pool.array())
    events = []
    for k in range(1, vehicle.n_stages + 1):
        s = si_section(d[f"stage{k}"])
        mode = s["ignition_mode"]
        value = {"release": 0.0, "delay": s.get("ignition_delay", 0.0), "time": s.get("ignition_time", 0.0),
                 "apoapsis": s.get("ignition_apoapsis_lead_ratio", 0.0)}[mode]
        events.append(StageEvents(ignition_mode=mode, ignition_value=value, separation_delay=s["separation_delay"]))
    return FlightParams(
        stages=stages, core=core, events=tuple(events), x0=x0, tick_powered=1.0 / sim["gnc_rate_powered"],
        tick_coast=1.0 / sim["gnc_rate_coast"], tick_vacuum_coast=1.0 / sim["gnc_rate_vacuum_coast"],
        tick_point_mass_powered=1.0 / sim["point_mass_rate_powered"],
        tick_point_mass_coast=1.0 / sim["point_mass_rate_coast"],
        steps_per_tick=int(sim["steps_per_tick_count"]),
        max_flight_time=sim["max_flight_time"], orbit_min_periapsis_alt=sim["orbit_min_periapsis_alt"],
        spent=_spent_bodies(vehicle),
    )
