"""One history row, named: :class:`LogRow` holds every logged quantity in SI units.

The history columns of :mod:`bellerophon.flight.output` are these fields with their unit
suffix appended (``alt`` -> ``alt_m``, ``lat`` -> ``lat_deg``), in this order; a test keeps
the two equal. Angles are radians here and leave the package in degrees.
"""
import math
from typing import NamedTuple

from ..constants import G0
from ._jit import njit_entry
from .dynamics import air_data, evaluate, nozzle_deflection
from .earth import dcm_ecef2ned, dcm_eci2ecef, ecef_velocity, eci_to_ecef_position
from .state import MASS, Q_B2I, R_ECI, U_TVC_Y, U_TVC_Z, V_ECI, W_BI_B
from .tvc import nutation_precession
from .vec import dcm_from_quat, euler321_from_dcm, mat_mul, transpose3


class LogRow(NamedTuple):
    t: float                    # [s] since stage-1 ignition
    stage: float                # configuration number
    r_eci_x: float              # [m]
    r_eci_y: float
    r_eci_z: float
    v_eci_x: float              # [m/s]
    v_eci_y: float
    v_eci_z: float
    r_ecef_x: float             # [m]
    r_ecef_y: float
    r_ecef_z: float
    lat: float                  # geodetic [rad]
    lon: float                  # [rad]
    alt: float                  # geodetic height [m]
    speed_eci: float            # [m/s]
    speed_ecef: float           # [m/s]
    q0: float                   # q_b2i, scalar first
    q1: float
    q2: float
    q3: float
    roll: float                 # 3-2-1 Euler angles of the body wrt NED [rad]
    pitch: float
    yaw: float
    pitch_cmd: float            # steering command [rad]
    yaw_cmd: float
    attitude_error: float       # pointing error of body x [rad]
    w_bi_b_x: float             # [rad/s]
    w_bi_b_y: float
    w_bi_b_z: float
    mass: float                 # [kg]
    thrust: float               # [N]
    isp: float                  # [s]
    mach: float
    qbar: float                 # [Pa]
    alpha: float                # total angle of attack [rad]
    temperature: float          # [K]
    pressure: float             # [Pa]
    density: float              # [kg/m³]
    tvc_delta: float            # nutation [rad]
    tvc_kappa: float            # precession [rad]
    tvc_delta_cmd: float        # commanded nutation [rad]
    moment_cmd_y: float         # [N m]
    moment_cmd_z: float


N_LOG = len(LogRow._fields)


@njit_entry
def write_log_row(log, row, t, x, u, phase, stage, core, pointing, pitch_cmd, yaw_cmd, moment_b):
    """Store the :class:`LogRow` of state x at time t in ``log[row]``."""
    r_eci = (x[R_ECI], x[R_ECI + 1], x[R_ECI + 2])
    loads = evaluate(t, x, u, phase, stage, core)
    air = air_data(t, r_eci, core.env)
    v_eci = (x[V_ECI], x[V_ECI + 1], x[V_ECI + 2])
    r_ecef = eci_to_ecef_position(r_eci, air.theta)
    v_ecef = ecef_velocity(r_eci, v_eci, air.theta)
    c_e2n = dcm_ecef2ned(air.lat, air.lon)
    c_i2b = dcm_from_quat((x[Q_B2I], x[Q_B2I + 1], x[Q_B2I + 2], x[Q_B2I + 3]))
    c_i2e = dcm_eci2ecef(air.theta)
    c_n2b = mat_mul(c_i2b, mat_mul(transpose3(c_i2e), transpose3(c_e2n)))
    roll, pitch, yaw = euler321_from_dcm(c_n2b)
    delta, kappa = nutation_precession(*nozzle_deflection(x, stage.tvc))
    mdot, thrust = loads.mdot, loads.thrust
    isp = thrust / (G0 * mdot) if mdot > 0.0 else math.nan
    delta_cmd = math.sqrt(u[U_TVC_Y] ** 2 + u[U_TVC_Z] ** 2)
    speed_eci = math.sqrt(v_eci[0] ** 2 + v_eci[1] ** 2 + v_eci[2] ** 2)
    speed_ecef = math.sqrt(v_ecef[0] ** 2 + v_ecef[1] ** 2 + v_ecef[2] ** 2)
    values = LogRow(
        t=t, stage=float(phase.stage),
        r_eci_x=r_eci[0], r_eci_y=r_eci[1], r_eci_z=r_eci[2],
        v_eci_x=v_eci[0], v_eci_y=v_eci[1], v_eci_z=v_eci[2],
        r_ecef_x=r_ecef[0], r_ecef_y=r_ecef[1], r_ecef_z=r_ecef[2],
        lat=air.lat, lon=air.lon, alt=air.alt,
        speed_eci=speed_eci, speed_ecef=speed_ecef,
        q0=x[Q_B2I], q1=x[Q_B2I + 1], q2=x[Q_B2I + 2], q3=x[Q_B2I + 3],
        roll=roll, pitch=pitch, yaw=yaw, pitch_cmd=pitch_cmd, yaw_cmd=yaw_cmd, attitude_error=pointing,
        w_bi_b_x=x[W_BI_B], w_bi_b_y=x[W_BI_B + 1], w_bi_b_z=x[W_BI_B + 2],
        mass=x[MASS], thrust=thrust, isp=isp,
        mach=loads.mach, qbar=loads.qbar, alpha=loads.alpha_t,
        temperature=air.temperature, pressure=air.pressure, density=air.density,
        tvc_delta=delta, tvc_kappa=kappa, tvc_delta_cmd=delta_cmd,
        moment_cmd_y=moment_b[1], moment_cmd_z=moment_b[2])
    for i in range(N_LOG):
        log[row, i] = values[i]
