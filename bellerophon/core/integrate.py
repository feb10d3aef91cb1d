"""Fixed-step RK4 and the compiled phase loop with the sampled-data autopilot.

``fly_phase`` runs one phase (a burn or a coast of one configuration) tick by tick:

    for each autopilot tick k (t_k = t0 + k·T from the integer counter, never t += dt):
        termination checks (impact, non-finite state, apoapsis ignition condition)
        navigation (perfect: the truth state) -> steering -> sliding-mode moment
            -> nozzle angles (burn) or RCS torque (coast); the command is held (ZOH)
        statistics; optional log row
        ``steps_per_tick`` RK4 steps of length T/steps; quaternion re-normalised after each

The last tick of a phase is shortened so that the phase ends exactly at ``t_end``: burnout
and separation fall on step boundaries and the fixed step never straddles a discontinuity.

A call flies at most ``max_steps`` RK4 steps and then returns ``SLICE_END`` with the tick to
resume from (the tick counter carries on, so a sliced phase is bit-identical to an unsliced
one); it also returns ``LOG_FULL`` before a history row that does not fit. Returning to
Python every few milliseconds is what lets a wall-time budget and Ctrl-C stop any flight.
"""
import math

import numpy as np

from ..constants import MU_EARTH
from ._jit import njit_entry
from .autopilot import integrate_error, sliding_mode_moment_b
from .atmosphere import atmosphere
from .dynamics import geodetic_position, nozzle_deflection, rhs
from .earth import dcm_ecef2ned, ecef_velocity
from .guidance import STEER_PITCH_PROGRAM, closed_loop_direction, pointing_command, steering_command
from .log import write_log_row
from .orbit import time_to_apoapsis
from .propulsion import mass_flow, mass_properties, thrust_from_flow
from .rk4 import finish_step, stage_state
from .state import (IGNITION_EVENT, IMPACT, LOG_FULL, LOSS_OF_CONTROL, MASS, NON_FINITE,
                    PHASE_END, POWERED, Q_B2I, QBAR_ALPHA_MIN, R_ECI, S_MAX_ALPHA, S_MAX_ALPHA_AIR, S_MAX_ATT_ERR,
                    S_MAX_DELTA, S_MAX_QBAR, S_MAX_QBAR_ALPHA, S_SAT_TIME, SLICE_END, U_GUIDE_LAMBDA, U_INTEGRAL, U_RCS, U_TVC_Y, U_TVC_Z,
                    V_ECI, W_BI_B)
from .tvc import gimbal_command, nutation_precession
from .vec import mat_vec


@njit_entry
def rk4_step(t, x, h, u, phase, stage, core, k1, k2, k3, k4, tmp):
    """One classical RK4 step of length h, in place on x; k1..k4, tmp are scratch arrays.

    Returns the :class:`~bellerophon.core.dynamics.Loads` at the start of the step.
    """
    out = rhs(t, x, u, phase, stage, core, k1)
    stage_state(tmp, x, 0.5 * h, k1)
    rhs(t + 0.5 * h, tmp, u, phase, stage, core, k2)
    stage_state(tmp, x, 0.5 * h, k2)
    rhs(t + 0.5 * h, tmp, u, phase, stage, core, k3)
    stage_state(tmp, x, h, k3)
    rhs(t + h, tmp, u, phase, stage, core, k4)
    finish_step(x, h, k1, k2, k3, k4)
    return out


@njit_entry
def gnc_tick(t, x, u, h, phase, stage, core):
    """Navigation (truth) -> steering -> autopilot -> allocation; writes the held command u and
    updates the autopilot integral (``u[U_INTEGRAL:]``) over the tick length h [s].

    Closed-loop stages also update the guidance memory ``u[U_GUIDE_*]`` (core/guidance.py).
    Returns (pointing error [rad], saturated, pitch_cmd, yaw_cmd, moment_cmd_b, geodetic altitude [m]).
    """
    r_eci = (x[R_ECI], x[R_ECI + 1], x[R_ECI + 2])
    v_eci = (x[V_ECI], x[V_ECI + 1], x[V_ECI + 2])
    q_b2i = (x[Q_B2I], x[Q_B2I + 1], x[Q_B2I + 2], x[Q_B2I + 3])
    w_bi_b = (x[W_BI_B], x[W_BI_B + 1], x[W_BI_B + 2])
    theta, lat, lon, alt = geodetic_position(t, r_eci, core.env)
    c_e2n = dcm_ecef2ned(lat, lon)
    v_ecef_n = mat_vec(c_e2n, ecef_velocity(r_eci, v_eci, theta))
    powered = phase.kind == POWERED
    motor = stage.motor
    closed_loop = powered and stage.steering.mode != STEER_PITCH_PROGRAM
    if powered and (closed_loop or not phase.point_mass):
        mdot = mass_flow(t - phase.t_ignition, motor, core.data)
        pressure = atmosphere(alt, core.env.atmosphere_model)[1]
        thrust = thrust_from_flow(mdot, pressure, motor)
    else:
        mdot, pressure, thrust = 0.0, 0.0, 0.0
    guided, i_f, rate_i = False, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    if closed_loop and mdot > 0.0:
        guided, i_f, rate_i = closed_loop_direction(t, r_eci, v_eci, thrust / mdot, x[MASS] / mdot, phase, stage,
                                                    core.guidance, u)
    if guided:
        q_d2i, w_di_d, pitch_cmd, yaw_cmd = pointing_command(i_f, rate_i, c_e2n, theta)
    else:
        q_d2i, w_di_d, pitch_cmd, yaw_cmd = steering_command(t, h, r_eci, v_ecef_n, lat, alt, c_e2n, theta,
                                                             core.guidance, core.data)
    if phase.point_mass:         # 3DOF: the body takes the commanded attitude and rate at the tick
        for i in range(4):
            x[Q_B2I + i] = q_d2i[i]
        for i in range(3):
            x[W_BI_B + i] = w_di_d[i]
        for i in range(U_GUIDE_LAMBDA):      # the held commands; the guidance memory stays
            u[i] = 0.0
        return 0.0, False, pitch_cmd, yaw_cmd, (0.0, 0.0, 0.0), alt
    s_cg, j, jdot = mass_properties(x[MASS], mdot, stage.mass)
    z = (u[U_INTEGRAL], u[U_INTEGRAL + 1], u[U_INTEGRAL + 2])
    gains = stage.autopilot if powered else core.rcs.gains
    moment_b, pointing, q_ev = sliding_mode_moment_b(q_b2i, w_bi_b, q_d2i, w_di_d, j, jdot, gains, powered, z)
    z = integrate_error(z, q_ev, h, gains)
    u[U_INTEGRAL], u[U_INTEGRAL + 1], u[U_INTEGRAL + 2] = z[0], z[1], z[2]
    if powered:
        d_y, d_z, saturated = gimbal_command(moment_b[1], moment_b[2], thrust, motor.thrust_station - s_cg,
                                             stage.tvc.limit)
        u[U_TVC_Y], u[U_TVC_Z] = d_y, d_z
        u[U_RCS], u[U_RCS + 1], u[U_RCS + 2] = 0.0, 0.0, 0.0
    else:
        lim = core.rcs.torque_max
        moment_b = (min(lim, max(-lim, moment_b[0])), min(lim, max(-lim, moment_b[1])),
                    min(lim, max(-lim, moment_b[2])))
        saturated = False
        u[U_TVC_Y], u[U_TVC_Z] = 0.0, 0.0
        u[U_RCS], u[U_RCS + 1], u[U_RCS + 2] = moment_b[0], moment_b[1], moment_b[2]
    return pointing, saturated, pitch_cmd, yaw_cmd, moment_b, alt


@njit_entry
def fly_phase(x, u, stats, log, n_logged, t0, tick0, max_steps, phase, stage, core):
    """Fly one phase from tick ``tick0`` of the grid t_k = t0 + k·phase.tick; x, u, log and stats
    are updated in place.

    Ends at ``phase.t_end``, at an event, after ``max_steps`` RK4 steps (``SLICE_END``: call
    again with the returned tick) or before a history row the full ``log`` cannot take
    (``LOG_FULL``: grow it and call again). ``phase.apoapsis_lead`` >= 0 ends a coast at the
    first tick where the Keplerian time to apoapsis is <= it (ignition by event).
    Returns (t, status, n_logged, tick).
    """
    n = x.shape[0]
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    tmp = np.empty(n)
    powered = phase.kind == POWERED
    tick_dt, t_end, log_every, steps_per_tick = phase.tick, phase.t_end, phase.log_every, phase.steps_per_tick
    tick = tick0
    steps = 0
    ignition_due = False
    while True:
        t = t0 + tick * tick_dt
        if t >= t_end - 1e-9:
            return t_end, IGNITION_EVENT if ignition_due else PHASE_END, n_logged, tick
        if steps >= max_steps:
            return t, SLICE_END, n_logged, tick
        log_now = log_every > 0 and tick % log_every == 0
        if log_now and n_logged >= log.shape[0]:
            return t, LOG_FULL, n_logged, tick
        h = min(tick_dt, t_end - t)
        finite = True
        for i in range(n):
            if not math.isfinite(x[i]):
                finite = False
        if not finite:
            return t, NON_FINITE, n_logged, tick
        if phase.apoapsis_lead >= 0.0 and not ignition_due:
            to_go = time_to_apoapsis((x[R_ECI], x[R_ECI + 1], x[R_ECI + 2]), (x[V_ECI], x[V_ECI + 1], x[V_ECI + 2]),
                                     MU_EARTH) - phase.apoapsis_lead
            if to_go <= 0.0:
                return t, IGNITION_EVENT, n_logged, tick
            if to_go < tick_dt:          # the condition is met inside this tick: end the coast there
                t_end, ignition_due = t + to_go, True
                h = to_go
        pointing, saturated, pitch_cmd, yaw_cmd, moment_b, alt = gnc_tick(t, x, u, h, phase, stage, core)
        if alt < 0.0:
            return t, IMPACT, n_logged, tick
        if log_now:
            write_log_row(log, n_logged, t, x, u, phase, stage, core, pointing, pitch_cmd, yaw_cmd, moment_b)
            n_logged += 1
        if powered and pointing > core.loss_of_control:
            return t, LOSS_OF_CONTROL, n_logged, tick
        if powered:
            delta = nutation_precession(*nozzle_deflection(x, stage.tvc))[0]
            stats[S_MAX_DELTA] = max(stats[S_MAX_DELTA], delta)
            stats[S_MAX_ATT_ERR] = max(stats[S_MAX_ATT_ERR], pointing)
            if saturated:
                stats[S_SAT_TIME] += h
        dt = h / steps_per_tick
        for j in range(steps_per_tick):
            out = rk4_step(t + j * dt, x, dt, u, phase, stage, core, k1, k2, k3, k4, tmp)
            if j == 0:       # air data at the tick, from the first RK4 stage
                stats[S_MAX_QBAR] = max(stats[S_MAX_QBAR], out.qbar)
                if out.qbar > QBAR_ALPHA_MIN:
                    stats[S_MAX_ALPHA] = max(stats[S_MAX_ALPHA], out.alpha_t)
                if out.qbar > 0.0:
                    stats[S_MAX_ALPHA_AIR] = max(stats[S_MAX_ALPHA_AIR], out.alpha_t)
                    stats[S_MAX_QBAR_ALPHA] = max(stats[S_MAX_QBAR_ALPHA], out.qbar * out.alpha_t)
        steps += steps_per_tick
        tick += 1
