"""Aircraft in the compiled core: right-hand side, pilot and servo tick, history row, phase loop.

docs/model.md §16. The state is the launcher's (core/state.py): position, velocity, attitude
quaternion, body rate, mass, plus the five servo positions and, on a flat Earth, the integrated
latitude and longitude. On the round rotating WGS84 Earth (default) the equations are the
launcher's: Newton in ECI with the flight's gravity model, the air moving with the Earth and the
wind. On a flat Earth (``env.flat_earth``, the RCAM's setting) the NED frame at the origin is
inertial: ṙ_n = v_n, v̇_n = C_bn F_b/m + (0, 0, g), with g constant (``env.gravity_fixed``) or WGS84
normal gravity, and the geodetic position follows from φ̇ = v_N/(M + h), λ̇ = v_E/((N + h) cos φ).

Rigid body with the product of inertia Ixz: the launcher's Euler equation with constant inertia
(:func:`bellerophon.core.dynamics.rate_derivative_ixz`, J ω̇ = M − ω × Jω; expanded, the closed
form of Stevens & Lewis, *Aircraft Control and Simulation*, eq. 1.5-6).

Servos: each surface and throttle follows its command through the first-order lag 1/(τ s + 1)
(τ = 0.05 s is the documents' 20/(s + 20)) with a rate limit; the command is the pilot table
(zero-order hold) plus the trim, plus the optional altitude hold on the elevator, clipped to the
position limits, sampled at the tick.
"""
import math
from typing import NamedTuple

import numpy as np

from ..constants import G0
from ._jit import njit, njit_entry
from .aircraft_aero import air_angles, aircraft_aero_b
from .atmosphere import atmosphere
from .dynamics import air_data, air_velocity_eci, geodetic_position, rate_derivative_ixz
from .earth import (GRAVITY_CONSTANT, GRAVITY_NONE, dcm_ecef2ned, dcm_eci2ecef, ecef_velocity, eci_to_ecef_position,
                    geodetic_to_ecef, gravity, meridian_radius, normal_gravity, prime_vertical_radius)
from .engines import engines_force_moment_b
from .state import (CTRL, FLAT_LAT, FLAT_LON, IMPACT, IMPULSE, LOG_FULL, MASS, N_CTRL, N_STATE, NON_FINITE,
                    PHASE_END, Q_B2I, R_ECI, SLICE_END, U_CTRL, U_HOLD_INTEGRAL, V_ECI, W_BI_B)
from .rk4 import finish_step, stage_state
from .table import held, interp
from .tvc import actuator_rate
from .vec import add3, cross3, dcm_from_quat, euler321_from_dcm, mat_mul, mat_t_vec, mat_vec, \
    quat_rate, transpose3

N_DELTA = 3          # surfaces: elevator (stabiliser), aileron, rudder; then the throttles


class AircraftLoads(NamedTuple):
    """What :func:`evaluate_aircraft` returns (SI; accelerations in the integration frame)."""
    accel: tuple            # CG acceleration: ECI (round Earth) or NED (flat Earth) [m/s²]
    wdot_b: tuple           # [rad/s²]
    thrust: float           # total [N]
    fuel_flow: float        # total [kg/s]
    v_air_b: tuple          # air-relative velocity, body axes [m/s]
    alpha: float            # [rad]
    beta: float             # [rad]
    alpha_dot: float        # [rad/s], from the kinematics
    qbar: float             # [Pa]
    mach: float
    load_factor: float      # n_z = −Z_b/(m g0): +1 in level flight [-]
    lat: float              # [rad]
    lon: float
    alt: float              # geodetic height [m]
    theta: float            # Greenwich angle (round Earth) [rad]
    temperature: float
    pressure: float
    density: float


@njit
def _air_and_frame(t, x, core):
    """(lat, lon, alt, θ, T, p, ρ, a, C_frame2b, v_air_frame, g_frame) for either Earth model."""
    env, data = core.env, core.data
    r = (x[R_ECI], x[R_ECI + 1], x[R_ECI + 2])
    v = (x[V_ECI], x[V_ECI + 1], x[V_ECI + 2])
    c_f2b = dcm_from_quat((x[Q_B2I], x[Q_B2I + 1], x[Q_B2I + 2], x[Q_B2I + 3]))
    if env.flat_earth:
        lat, lon, alt, theta = x[FLAT_LAT], x[FLAT_LON], -r[2], 0.0
        temperature, pressure, density, a_sound = atmosphere(alt, env.atmosphere_model)
        density *= env.density_scale
        wind = (interp(alt, data, env.wind_table, 1) + env.wind_north_offset,
                interp(alt, data, env.wind_table, 2) + env.wind_east_offset, 0.0)
        v_air = (v[0] - wind[0], v[1] - wind[1], v[2])
        if env.gravity_model == GRAVITY_CONSTANT:
            g = (0.0, 0.0, env.gravity_fixed)
        elif env.gravity_model == GRAVITY_NONE:
            g = (0.0, 0.0, 0.0)
        else:
            g = (0.0, 0.0, normal_gravity(lat, alt))
    else:
        theta, lat, lon, alt, temperature, pressure, density, a_sound = air_data(t, r, env)
        v_air = air_velocity_eci(r, v, lat, lon, alt, theta, env, data)
        g = gravity(r, env.gravity_model)
    if env.density_fixed > 0.0:
        density = env.density_fixed
    return lat, lon, alt, theta, temperature, pressure, density, a_sound, c_f2b, v_air, g


@njit
def _forces(x, v_air_b, w_b, alpha_dot, density, aircraft):
    """Body-axis force and moment about the CG (aerodynamics + engines), the total thrust and fuel
    flow; with the usable fuel gone (mass at the dry mass) the engines give nothing."""
    delta = (x[CTRL], x[CTRL + 1], x[CTRL + 2])
    f_aero, m_aero = aircraft_aero_b(v_air_b, w_b, alpha_dot, density, delta, aircraft.aero)
    throttles = (x[CTRL + 3], x[CTRL + 4]) if x[MASS] > aircraft.mass.dry_mass else (0.0, 0.0)
    f_eng, m_eng, thrust, flow = engines_force_moment_b(throttles, aircraft.engines, density, v_air_b[0])
    return add3(f_aero, f_eng), add3(m_aero, m_eng), thrust, flow


@njit_entry
def evaluate_aircraft(t, x, aircraft, core):
    """Every model at (t, x): an :class:`AircraftLoads`.

    α̇ (for the C_Lα̇, C_mα̇ terms) comes from a first pass without it: α̇ = (u ẇ − w u̇)/(u² + w²)
    with the body-axis air-relative acceleration C_fb a − ω × v_air,b (the Earth-rate terms of
    order ω_e v ≈ 0.02 m/s² left out).
    """
    lat, lon, alt, theta, temperature, pressure, density, a_sound, c_f2b, v_air_f, g = _air_and_frame(t, x, core)
    v_air_b = mat_vec(c_f2b, v_air_f)
    w_b = (x[W_BI_B], x[W_BI_B + 1], x[W_BI_B + 2])
    m = x[MASS]
    force_b, moment_b, thrust, flow = _forces(x, v_air_b, w_b, 0.0, density, aircraft)
    u, v, w = v_air_b
    alpha_dot = 0.0
    if u * u + w * w > 1e-6:
        acc_b = add3(mat_vec(c_f2b, g), (force_b[0] / m, force_b[1] / m, force_b[2] / m))
        acc_b = add3(acc_b, cross3(v_air_b, w_b))          # − ω × v = v × ω
        alpha_dot = (u * acc_b[2] - w * acc_b[0]) / (u * u + w * w)
        force_b, moment_b, thrust, flow = _forces(x, v_air_b, w_b, alpha_dot, density, aircraft)
    f_frame = mat_t_vec(c_f2b, force_b)
    accel = (f_frame[0] / m + g[0], f_frame[1] / m + g[1], f_frame[2] / m + g[2])
    wdot_b = rate_derivative_ixz(moment_b, w_b, aircraft.mass.inertia, aircraft.mass.ixz, (0.0, 0.0, 0.0), 0.0)
    speed, alpha, beta = air_angles(v_air_b)
    return AircraftLoads(accel, wdot_b, thrust, flow, v_air_b, alpha, beta, alpha_dot, 0.5 * density * speed * speed,
                         speed / a_sound, -force_b[2] / (m * G0), lat, lon, alt, theta, temperature, pressure, density)


@njit_entry
def rhs_aircraft(t, x, u, aircraft, core, dx):
    """dx = f(t, x, u) of an aircraft; returns the :class:`AircraftLoads`."""
    out = evaluate_aircraft(t, x, aircraft, core)
    qdot = quat_rate((x[Q_B2I], x[Q_B2I + 1], x[Q_B2I + 2], x[Q_B2I + 3]), (x[W_BI_B], x[W_BI_B + 1], x[W_BI_B + 2]))
    for i in range(N_STATE):
        dx[i] = 0.0
    for i in range(3):
        dx[R_ECI + i] = x[V_ECI + i]
        dx[V_ECI + i] = out.accel[i]
        dx[W_BI_B + i] = out.wdot_b[i]
    for i in range(4):
        dx[Q_B2I + i] = qdot[i]
    ctl = aircraft.controls
    for i in range(N_CTRL):
        dx[CTRL + i] = actuator_rate(u[U_CTRL + i], x[CTRL + i], ctl.time_constant, ctl.rate[i])
    dx[IMPULSE] = out.thrust
    dx[MASS] = -out.fuel_flow
    if core.env.flat_earth:
        lat, h = x[FLAT_LAT], -x[R_ECI + 2]
        dx[FLAT_LAT] = x[V_ECI] / (meridian_radius(lat) + h)
        dx[FLAT_LON] = x[V_ECI + 1] / ((prime_vertical_radius(lat) + h) * math.cos(lat))
    return out


@njit
def rk4_step_aircraft(t, x, h, u, aircraft, core, k1, k2, k3, k4, tmp):
    """One classical RK4 step of an aircraft, in place on x (quaternion re-normalised)."""
    out = rhs_aircraft(t, x, u, aircraft, core, k1)
    stage_state(tmp, x, 0.5 * h, k1)
    rhs_aircraft(t + 0.5 * h, tmp, u, aircraft, core, k2)
    stage_state(tmp, x, 0.5 * h, k2)
    rhs_aircraft(t + 0.5 * h, tmp, u, aircraft, core, k3)
    stage_state(tmp, x, h, k3)
    rhs_aircraft(t + h, tmp, u, aircraft, core, k4)
    finish_step(x, h, k1, k2, k3, k4)
    return out


@njit
def _ned_velocity(r_eci, v_eci, lat, lon, theta):
    """Earth-relative velocity in local NED [m/s] on the round rotating Earth."""
    return mat_vec(dcm_ecef2ned(lat, lon), ecef_velocity(r_eci, v_eci, theta))


@njit
def _height_and_climb(t, x, core):
    """(geodetic height h [m], climb rate ḣ = −v_down [m/s]) for either Earth model."""
    if core.env.flat_earth:
        return -x[R_ECI + 2], -x[V_ECI + 2]
    r_eci = (x[R_ECI], x[R_ECI + 1], x[R_ECI + 2])
    theta, lat, lon, alt = geodetic_position(t, r_eci, core.env)
    return alt, -_ned_velocity(r_eci, (x[V_ECI], x[V_ECI + 1], x[V_ECI + 2]), lat, lon, theta)[2]


@njit_entry
def pilot_tick(t, dt, x, u, aircraft, core):
    """Servo commands at t -> u[U_CTRL:]: pilot table (held) + trim, plus the altitude hold's
    Δδe = k_h (h − h_ref) + k_ḣ ḣ + k_i ∫(h − h_ref) dt on the elevator, clipped to the position
    limits. The integral advances by (h − h_ref) dt (dt: the tick) only while the elevator
    command is inside its limits (no wind-up against a stop)."""
    ctl, tab, hold = aircraft.controls, aircraft.pilot_table, aircraft.altitude_hold
    for i in range(N_CTRL):
        cmd = held(t, core.data, tab, i + 1) + aircraft.trim_controls[i]
        if i == 0 and hold.active:
            alt, climb = _height_and_climb(t, x, core)
            error = alt - hold.alt_ref
            cmd += hold.k_alt * error + hold.k_climb * climb + hold.k_integral * u[U_HOLD_INTEGRAL]
            if ctl.low[0] < cmd < ctl.high[0]:
                u[U_HOLD_INTEGRAL] += error * dt
        u[U_CTRL + i] = min(ctl.high[i], max(ctl.low[i], cmd))


class AircraftLogRow(NamedTuple):
    t: float                    # [s]
    lat: float                  # geodetic [rad]
    lon: float                  # [rad]
    alt: float                  # geodetic height [m]
    r_ecef_x: float             # [m]
    r_ecef_y: float
    r_ecef_z: float
    north: float                # flat Earth: NED position from the origin; round Earth: NaN [m]
    east: float
    v_north: float              # Earth-relative velocity, local NED [m/s]
    v_east: float
    v_down: float
    airspeed: float             # [m/s]
    u_b: float                  # air-relative velocity, body axes [m/s]
    v_b: float
    w_b: float
    alpha: float                # [rad]
    beta: float                 # [rad]
    roll: float                 # 3-2-1 Euler angles of the body wrt local NED [rad]
    pitch: float
    yaw: float
    p: float                    # body rates wrt the inertial frame [rad/s]
    q: float
    r: float
    elevator: float             # servo positions [rad]
    aileron: float
    rudder: float
    throttle1_ratio: float      # [-]
    throttle2_ratio: float
    elevator_cmd: float         # servo commands [rad]
    aileron_cmd: float
    rudder_cmd: float
    thrust: float               # [N]
    fuel_flow: float            # [kg/s]
    mass: float                 # [kg]
    mach: float
    qbar: float                 # [Pa]
    load_factor_ratio: float    # n_z [-]
    density: float              # [kg/m³]


N_AIRCRAFT_LOG = len(AircraftLogRow._fields)


@njit_entry
def write_aircraft_row(log, row, t, x, u, aircraft, core):
    """Store the :class:`AircraftLogRow` of state x at time t in ``log[row]``."""
    out = evaluate_aircraft(t, x, aircraft, core)
    c_f2b = dcm_from_quat((x[Q_B2I], x[Q_B2I + 1], x[Q_B2I + 2], x[Q_B2I + 3]))
    v = (x[V_ECI], x[V_ECI + 1], x[V_ECI + 2])
    if core.env.flat_earth:
        r_ecef = geodetic_to_ecef(out.lat, out.lon, out.alt)
        c_n2b = c_f2b
        v_n = v
        north, east = x[R_ECI], x[R_ECI + 1]
    else:
        r_eci = (x[R_ECI], x[R_ECI + 1], x[R_ECI + 2])
        r_ecef = eci_to_ecef_position(r_eci, out.theta)
        c_e2n = dcm_ecef2ned(out.lat, out.lon)
        c_n2b = mat_mul(c_f2b, mat_mul(transpose3(dcm_eci2ecef(out.theta)), transpose3(c_e2n)))
        v_n = _ned_velocity(r_eci, v, out.lat, out.lon, out.theta)
        north, east = math.nan, math.nan
    roll, pitch, yaw = euler321_from_dcm(c_n2b)
    vb = out.v_air_b
    values = AircraftLogRow(
        t=t, lat=out.lat, lon=out.lon, alt=out.alt, r_ecef_x=r_ecef[0], r_ecef_y=r_ecef[1], r_ecef_z=r_ecef[2],
        north=north, east=east, v_north=v_n[0], v_east=v_n[1], v_down=v_n[2],
        airspeed=math.sqrt(vb[0] ** 2 + vb[1] ** 2 + vb[2] ** 2), u_b=vb[0], v_b=vb[1], w_b=vb[2],
        alpha=out.alpha, beta=out.beta, roll=roll, pitch=pitch, yaw=yaw,
        p=x[W_BI_B], q=x[W_BI_B + 1], r=x[W_BI_B + 2],
        elevator=x[CTRL], aileron=x[CTRL + 1], rudder=x[CTRL + 2], throttle1_ratio=x[CTRL + 3], throttle2_ratio=x[CTRL + 4],
        elevator_cmd=u[U_CTRL], aileron_cmd=u[U_CTRL + 1], rudder_cmd=u[U_CTRL + 2],
        thrust=out.thrust, fuel_flow=out.fuel_flow, mass=x[MASS], mach=out.mach, qbar=out.qbar, load_factor_ratio=out.load_factor, density=out.density)
    for i in range(N_AIRCRAFT_LOG):
        log[row, i] = values[i]


# statistics of an aircraft flight (stats array slots)
A_MAX_LOAD, A_MIN_LOAD, A_MAX_ALPHA, A_MAX_BETA, A_MIN_AIRSPEED, A_MAX_AIRSPEED, A_MIN_ALT, A_MAX_ALT = range(8)
N_AIRCRAFT_STATS = 8


@njit_entry
def fly_aircraft(x, u, stats, log, n_logged, t0, tick0, max_steps, phase, aircraft, core):
    """Fly an aircraft from tick ``tick0`` of t_k = t0 + k·phase.tick to ``phase.t_end``, like
    :func:`bellerophon.core.integrate.fly_phase` (slices, full log, impact, non-finite state):
    at each tick the pilot commands are sampled and held, statistics updated, a row logged.
    Returns (t, status, n_logged, tick)."""
    k1 = np.empty(N_STATE)
    k2 = np.empty(N_STATE)
    k3 = np.empty(N_STATE)
    k4 = np.empty(N_STATE)
    tmp = np.empty(N_STATE)
    tick_dt, t_end, log_every, steps_per_tick = phase.tick, phase.t_end, phase.log_every, phase.steps_per_tick
    tick = tick0
    steps = 0
    while True:
        t = t0 + tick * tick_dt
        if t >= t_end - 1e-9:
            return t_end, PHASE_END, n_logged, tick
        if steps >= max_steps:
            return t, SLICE_END, n_logged, tick
        log_now = log_every > 0 and tick % log_every == 0
        if log_now and n_logged >= log.shape[0]:
            return t, LOG_FULL, n_logged, tick
        for i in range(N_STATE):
            if not math.isfinite(x[i]):
                return t, NON_FINITE, n_logged, tick
        h = min(tick_dt, t_end - t)
        pilot_tick(t, h, x, u, aircraft, core)
        if log_now:
            write_aircraft_row(log, n_logged, t, x, u, aircraft, core)
            n_logged += 1
        dt = h / steps_per_tick
        for j in range(steps_per_tick):
            out = rk4_step_aircraft(t + j * dt, x, dt, u, aircraft, core, k1, k2, k3, k4, tmp)
            if j == 0:
                if out.alt < 0.0:
                    return t, IMPACT, n_logged, tick
                speed = math.sqrt(out.v_air_b[0] ** 2 + out.v_air_b[1] ** 2 + out.v_air_b[2] ** 2)
                stats[A_MAX_LOAD] = max(stats[A_MAX_LOAD], out.load_factor)
                stats[A_MIN_LOAD] = min(stats[A_MIN_LOAD], out.load_factor)
                stats[A_MAX_ALPHA] = max(stats[A_MAX_ALPHA], abs(out.alpha))
                stats[A_MAX_BETA] = max(stats[A_MAX_BETA], abs(out.beta))
                stats[A_MIN_AIRSPEED] = min(stats[A_MIN_AIRSPEED], speed)
                stats[A_MAX_AIRSPEED] = max(stats[A_MAX_AIRSPEED], speed)
                stats[A_MIN_ALT] = min(stats[A_MIN_ALT], out.alt)
                stats[A_MAX_ALT] = max(stats[A_MAX_ALT], out.alt)
        steps += steps_per_tick
        tick += 1
