"""Steering: the pitch-program table or closed-loop insertion guidance -> desired attitude
q_d2i and desired rate w_di_d.

docs/model.md §8.4 / §10.1: commanded 3-2-1 Euler angles of the desired frame D relative to the
local NED frame (roll 0, pitch θ_c(t) above the local horizontal, heading ψ_c), so
C_i2d = C_n2d(θ_c, ψ_c) · C_e2n(lat, lon) · C_i2e(t); the desired rate is
w_di_d = w_dn_d + C_n2d w_ni_n with w_dn_d = (−ψ̇ sinθ, θ̇, ψ̇ cosθ) and w_ni_n the Earth rate plus
the transport rate, so that the commanded attitude turns with the local horizontal.

Heading reference (§10.1): ``HEADING_LOCAL`` reads ψ_c from the table (measured from the north
of the current sub-point); ``HEADING_LAUNCH_PLANE`` keeps body x in the inertially fixed plane
through the launch point with the table's initial azimuth (normal ``plane_normal_eci``), as real
ascent guidance does; its heading rate ψ̇ (up to ≈ 6e-4 rad/s in the upper stages) follows from
the vehicle's motion (:func:`_launch_plane_heading`). The command is held over a tick, so the
table's rates are its mean rates over that tick (:func:`steering_command`).

Closed loop (§10.2, per stage ``steering_mode = "linear_tangent"``): in a burn, the
linear-tangent thrust direction of :mod:`.linear_tangent` is solved again every
``guidance.solution_period`` from the navigation state (here the truth state: perfect
navigation) and flown in between; body x is commanded along it. Within ``guidance.freeze_time`` of burnout the last solution is flown unchanged (its gains
grow without bound as the time to go vanishes). Where no solution exists, the table flies.
"""
import math

from ..constants import MU_EARTH, OMEGA_EARTH
from ._jit import njit
from .earth import dcm_eci2ecef, transport_rate_ned
from .linear_tangent import solve_coast_apoapsis, solve_insertion, thrust_direction
from .orbit import orbit_elements
from .state import (U_GUIDE_AIM_RADIUS, U_GUIDE_AIM_STAGE, U_GUIDE_LAMBDA, U_GUIDE_LAMBDA_DOT, U_GUIDE_STAGE,
                    U_GUIDE_T_LAMBDA, U_GUIDE_T_SOLVED)
from .table import interp, slope
from .vec import add3, cross3, dcm_from_euler321, dot3, mat_mul, mat_t_vec, mat_vec, norm3, quat_from_dcm, sub3, unit3

HEADING_LAUNCH_PLANE = 0
HEADING_LOCAL = 1

STEER_PITCH_PROGRAM = 0      # Steering.mode: the table
STEER_INSERTION = 1          # linear tangent, burn out horizontal at the target radius
STEER_COAST_APOAPSIS = 2     # linear tangent (constant direction), the next coast's apoapsis at the target radius


@njit
def steering_command(t, h, r_eci, v_ecef_n, lat, alt, c_e2n, theta, guidance, data):
    """Desired attitude at time t, and its rate over the tick [t, t + h] that the command is held.

    ``guidance``: :class:`~bellerophon.params.types.Guidance` (its steering table lives in ``data``).
    ``v_ecef_n``: Earth-relative velocity in NED [m/s]; ``c_e2n``: the local NED frame at the
    geodetic latitude ``lat``; ``theta``: Greenwich angle [rad].
    The table's rates are its mean rates over the tick, (θ(t + h) − θ(t))/h: exact between
    knots, and a tick that starts on or just before a knot turns at the rate it flies, not at the
    rate of the segment it starts in (docs/model.md §8.4).
    Returns (q_d2i, w_di_d, pitch_cmd, yaw_cmd).
    """
    tab = guidance.steering_table
    pitch = interp(t, data, tab, 1)
    pitch_rate = _mean_rate(t, h, data, tab, 1)
    c_i2n = mat_mul(c_e2n, dcm_eci2ecef(theta))
    w_ni_n = add3(transport_rate_ned(lat, alt, v_ecef_n[0], v_ecef_n[1]),
                  mat_vec(c_e2n, (0.0, 0.0, OMEGA_EARTH)))
    if guidance.heading_reference == HEADING_LOCAL:
        yaw = interp(t, data, tab, 2)
        yaw_rate = _mean_rate(t, h, data, tab, 2)
    else:
        yaw, yaw_rate = _launch_plane_heading(r_eci, v_ecef_n, c_i2n, w_ni_n, guidance.plane_normal_eci)
    c_n2d = dcm_from_euler321(0.0, pitch, yaw)
    q_d2i = quat_from_dcm(mat_mul(c_n2d, c_i2n))
    w_dn_d = (-yaw_rate * math.sin(pitch), pitch_rate, yaw_rate * math.cos(pitch))
    w_di_d = add3(w_dn_d, mat_vec(c_n2d, w_ni_n))
    return q_d2i, w_di_d, pitch, yaw


@njit
def _mean_rate(t, h, data, tab, c):
    """Mean rate of column c of ``tab`` over [t, t + h] (its slope at t when h = 0)."""
    if h <= 0.0:
        return slope(t, data, tab, c)
    return (interp(t + h, data, tab, c) - interp(t, data, tab, c)) / h


@njit
def _launch_plane_heading(r_eci, v_ecef_n, c_i2n, w_ni_n, plane_n):
    """Heading ψ [rad] of the downrange direction d = n × r̂ of the inertially fixed launch plane
    (normal ``plane_n``, ECI) at r_eci, and its rate ψ̇ [rad/s].

    With d_n = C_i2n d: ḋ_n = C_i2n (n × dr̂/dt) − ω_ni_n × d_n (the NED frame turns at ω_ni),
    dr̂/dt = (v − (r̂·v) r̂)/|r| with the inertial velocity v = C_i2n^T v_n + ω_e × r, and
    ψ̇ = (d_N ḋ_E − d_E ḋ_N)/(d_N² + d_E²)."""
    r, r_hat = norm3(r_eci), unit3(r_eci)
    d_n = mat_vec(c_i2n, cross3(plane_n, r_hat))
    v_eci = add3(mat_t_vec(c_i2n, v_ecef_n), (-OMEGA_EARTH * r_eci[1], OMEGA_EARTH * r_eci[0], 0.0))
    radial = dot3(r_hat, v_eci)
    r_hat_dot = ((v_eci[0] - radial * r_hat[0]) / r, (v_eci[1] - radial * r_hat[1]) / r,
                 (v_eci[2] - radial * r_hat[2]) / r)
    dd_n = sub3(mat_vec(c_i2n, cross3(plane_n, r_hat_dot)), cross3(w_ni_n, d_n))
    yaw_rate = (d_n[0] * dd_n[1] - d_n[1] * dd_n[0]) / (d_n[0] * d_n[0] + d_n[1] * d_n[1])
    return math.atan2(d_n[1], d_n[0]), yaw_rate


@njit
def _aim_radius(r_eci, v_eci, phase, stage, guidance, u):
    """The radius this burn aims at, chosen at its first tick and held: the target radius, or for
    an insertion burn the apoapsis it starts under when that is lower (the coast-apoapsis aim
    of the stage before lowered the coast for energy, §10.2)."""
    if u[U_GUIDE_AIM_STAGE] != phase.stage:
        aim = guidance.target_radius
        if stage.steering.mode == STEER_INSERTION:
            aim = min(aim, orbit_elements(r_eci, v_eci, MU_EARTH)[7])
        u[U_GUIDE_AIM_RADIUS] = aim
        u[U_GUIDE_AIM_STAGE] = phase.stage
    return u[U_GUIDE_AIM_RADIUS]


@njit
def closed_loop_direction(t, r_eci, v_eci, v_ex, tau, phase, stage, guidance, u):
    """Thrust direction of the stage's closed-loop law (ECI) and its rate; the held solution lives
    in ``u[U_GUIDE_*]``. ``v_ex``: effective exhaust velocity [m/s]; ``tau`` = m/ṁ [s].
    A new solution every ``guidance.solution_period`` (the last one flown in between).
    Returns (ok, i_f, di_f/dt); ok = False: no solution, fly the table.
    """
    t_go = stage.motor.burn_time - (t - phase.t_ignition)
    due = u[U_GUIDE_STAGE] != phase.stage or t - u[U_GUIDE_T_SOLVED] >= guidance.solution_period - 1e-9
    if t_go > guidance.freeze_time and due:
        aim = _aim_radius(r_eci, v_eci, phase, stage, guidance, u)
        if stage.steering.mode == STEER_INSERTION:
            ok, lam, lam_dot, t_rel = solve_insertion(r_eci, v_eci, t_go, v_ex, tau, aim, MU_EARTH)
        else:
            ok, lam, lam_dot, t_rel = solve_coast_apoapsis(r_eci, v_eci, t_go, v_ex, tau, aim, stage.steering.next_delta_v,
                                                           MU_EARTH)
        if ok:
            for i in range(3):
                u[U_GUIDE_LAMBDA + i] = lam[i]
                u[U_GUIDE_LAMBDA_DOT + i] = lam_dot[i]
            u[U_GUIDE_T_LAMBDA] = t + t_rel
            u[U_GUIDE_STAGE] = phase.stage
            u[U_GUIDE_T_SOLVED] = t
        else:
            u[U_GUIDE_STAGE] = 0.0
    if u[U_GUIDE_STAGE] != phase.stage:
        return False, (1.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    i_f, rate = thrust_direction(t, (u[U_GUIDE_LAMBDA], u[U_GUIDE_LAMBDA + 1], u[U_GUIDE_LAMBDA + 2]),
                                 (u[U_GUIDE_LAMBDA_DOT], u[U_GUIDE_LAMBDA_DOT + 1], u[U_GUIDE_LAMBDA_DOT + 2]),
                                 u[U_GUIDE_T_LAMBDA])
    return True, i_f, rate


@njit
def pointing_command(i_f, rate_i, c_e2n, theta):
    """Desired frame with body x along the ECI unit vector ``i_f`` (no roll about the local NED
    construction of :func:`steering_command`), its rate w_di_d = C_i2d (i_f × di_f/dt), and the
    pitch above the local horizontal and heading of i_f. Returns (q_d2i, w_di_d, pitch, yaw)."""
    c_i2n = mat_mul(c_e2n, dcm_eci2ecef(theta))
    f_n = mat_vec(c_i2n, i_f)
    pitch = math.atan2(-f_n[2], math.hypot(f_n[0], f_n[1]))
    yaw = math.atan2(f_n[1], f_n[0])
    c_i2d = mat_mul(dcm_from_euler321(0.0, pitch, yaw), c_i2n)
    return quat_from_dcm(c_i2d), mat_vec(c_i2d, cross3(i_f, rate_i)), pitch, yaw
