"""An aircraft linearised about its trim: the local-level model and the Jacobians of the compiled model.

Issue 8, first part (aircraft). No second, hand-written linear model: A = ∂f/∂x and B = ∂f/∂u
are central differences of the same compiled right-hand side that flies the aircraft
(:func:`bellerophon.core.aircraft.evaluate_aircraft` through :func:`bellerophon.flight.trim._body_derivatives`,
the body-axis derivatives the trim solves, and :func:`bellerophon.core.aircraft.rhs_aircraft` for the
servos), evaluated on full state vectors built from a minimal set of local-level states:

    V [m/s], α, β [rad]        air-relative velocity (body axes: V cos α cos β, V sin β, V sin α cos β)
    p, q, r [rad/s]            body rate relative to the local NED frame
    φ, θ, ψ [rad]              3-2-1 Euler angles of the body wrt local NED
    h [m]                      geodetic height
    δe, δa, δr [rad], τ [-]    servo positions (the 1/(τ_s s + 1) actuators; τ moves both engines)

inputs: the elevator, aileron, rudder and throttle commands (with ``servos=False`` the servo
positions themselves are the inputs and the four servo states are dropped). The attitude is
perturbed by a small rotation of the quaternion (through the Euler angles: the quaternion stays
a unit quaternion; its four components are never perturbed one by one). North and east position
are left out: nothing depends on them on a flat Earth, and on the round Earth only through the
slow change of gravity and latitude.

The local derivatives are: V̇, α̇, β̇ from the body-axis acceleration relative to the Earth
(``_body_derivatives``: C_fb a + v_b × ω, with a_rel = a − 2ω_e × v − ω_e × (ω_e × r) on the round
Earth); ṗ, q̇, ṙ = ω̇_bi + ω_bn × (C_bn ω_ni) (ω_ni: Earth and transport rate); the Euler-angle
kinematics φ̇ = p + (q sin φ + r cos φ) tan θ, θ̇ = q cos φ − r sin φ, ψ̇ = (q sin φ + r cos φ)/cos θ;
ḣ = −(C_nb v_air)_down (the air moves with the Earth; the wind is horizontal); the servo rates from
the compiled right-hand side. This is exact for the flat Earth (the RCAM). On the round rotating
Earth it is a local-level approximation: the rate of change of ω_ni (~1e-4 rad/s, Earth rate and
transport rate) and the dependence on north/east position are left out, and Earth rotation leaves
a small lateral residual at the trim (reported by the trim); these terms are of order 1e-4 rad/s
and negligible against the aircraft modes (the slowest, the phugoid, is ~0.05 rad/s). Still air
is assumed for the velocity derivative (a wind shear's −∂W/∂h ḣ is not in ``_body_derivatives``).

Steps: state k is perturbed by ±ε s_k with s_k its scale (:func:`step_scales`: V0, 1 rad, 1 rad/s,
1 km, 1 rad, throttle 1); the Jacobian is taken at ε = 1e-5 and again at ε = 1e-4, and the largest
scaled difference between the two is reported (``step_check``).

The modes of a linearisation are in :mod:`bellerophon.linear.modes`, their identification from a
flown response in :mod:`bellerophon.linear.identify`.
"""
import math
from dataclasses import dataclass, field

import numpy as np

from bellerophon.constants import OMEGA_EARTH
from bellerophon.core import earth, vec
from bellerophon.core.aircraft import evaluate_aircraft, rhs_aircraft
from bellerophon.core.state import CTRL, FLAT_LAT, FLAT_LON, MASS, N_CMD, N_STATE, Q_B2I, R_ECI, U_CTRL, V_ECI, W_BI_B
from bellerophon.errors import InputError
from bellerophon.flight.trim import _body_derivatives, trim
from bellerophon.params.pack import si_section
from bellerophon.params.pack_aircraft import aircraft_models

RIGID_STATES = ("V", "alpha", "beta", "p", "q", "r", "phi", "theta", "psi", "h")
SERVO_STATES = ("elevator", "aileron", "rudder", "throttle")
INPUTS = ("elevator_cmd", "aileron_cmd", "rudder_cmd", "throttle_cmd")
UNITS = {"V": "m/s", "alpha": "rad", "beta": "rad", "p": "rad/s", "q": "rad/s", "r": "rad/s", "phi": "rad",
         "theta": "rad", "psi": "rad", "h": "m", "elevator": "rad", "aileron": "rad", "rudder": "rad",
         "throttle": "-", "elevator_cmd": "rad", "aileron_cmd": "rad", "rudder_cmd": "rad", "throttle_cmd": "-"}
LONGITUDINAL = ("V", "alpha", "q", "theta", "h", "elevator", "throttle")
LATERAL = ("beta", "p", "r", "phi", "psi", "aileron", "rudder")
EPS_STEPS = (1e-5, 1e-4)        # relative steps: the Jacobian, and the check


def step_scales(states, v0):
    """Per-state scale s_k of the difference step ±ε s_k (V0 for V, 1 km for h, 1 for the rest)."""
    return np.array([v0 if s == "V" else 1000.0 if s == "h" else 1.0 for s in states])


# --------------------------------------------------------------------------- the local model


class LocalModel:
    """The compiled aircraft model seen through the local-level states (module docstring).

    ``state(xi)`` builds the full state vector; ``derivative(xi, u)`` is ξ̇ = f(ξ, u).
    """

    def __init__(self, vehicle, trim_result, servos=True):
        self.vehicle, self.trim, self.servos = vehicle, trim_result, servos
        self.aircraft, self.core = aircraft_models(vehicle)
        self.env = self.core.env
        self.flat = bool(self.env.flat_earth)
        init = si_section(vehicle.data["initial"])
        self.lat, self.lon = init["lat"], init["lon"]
        self.wind = vehicle.table("environment.wind_table")
        self.mass = si_section(vehicle.data["mass"])["mass"]
        self.states = RIGID_STATES + (SERVO_STATES if servos else ())
        self.inputs = INPUTS if servos else SERVO_STATES
        c = trim_result.controls
        self.x0 = np.array([trim_result.airspeed, trim_result.alpha, 0.0, 0.0, 0.0, 0.0, init["roll"],
                            trim_result.pitch, init["heading"], trim_result.alt]
                           + ([c[0], c[1], c[2], c[3]] if servos else []))
        self.u0 = np.array([c[0], c[1], c[2], c[3]])

    def _wind_n(self, h):
        w = self.wind
        return (float(np.interp(h, w["alt_m"], w["wind_north_m_per_s"])) + self.env.wind_north_offset,
                float(np.interp(h, w["alt_m"], w["wind_east_m_per_s"])) + self.env.wind_east_offset, 0.0)

    def state(self, xi, u):
        """Full state vector (core/state.py) of local states ξ; the servo positions are ξ's (or u's,
        without servo states). Returns (x, C_n2b, ω_ni in body axes)."""
        speed, alpha, beta, p, q, r, phi, theta, psi, h = xi[:10]
        delta = xi[10:14] if self.servos else u
        v_air_b = (speed * math.cos(alpha) * math.cos(beta), speed * math.sin(beta),
                   speed * math.sin(alpha) * math.cos(beta))
        c_n2b = vec.dcm_from_euler321(phi, theta, psi)
        v_n = vec.add3(vec.mat_t_vec(c_n2b, v_air_b), self._wind_n(h))
        x = np.zeros(N_STATE)
        if self.flat:
            x[R_ECI:R_ECI + 3] = (0.0, 0.0, -h)
            x[V_ECI:V_ECI + 3] = v_n
            x[Q_B2I:Q_B2I + 4] = vec.quat_from_dcm(c_n2b)
            x[W_BI_B:W_BI_B + 3] = (p, q, r)
            x[FLAT_LAT], x[FLAT_LON] = self.lat, self.lon
            w_ni_b = (0.0, 0.0, 0.0)
        else:
            th = self.env.greenwich_angle
            c_e2n = earth.dcm_ecef2ned(self.lat, self.lon)
            c_i2n = vec.mat_mul(c_e2n, earth.dcm_eci2ecef(th))
            r_ecef = earth.geodetic_to_ecef(self.lat, self.lon, h)
            x[R_ECI:R_ECI + 3] = earth.ecef_to_eci_position(r_ecef, th)
            x[V_ECI:V_ECI + 3] = earth.eci_velocity(r_ecef, vec.mat_t_vec(c_e2n, v_n), th)
            x[Q_B2I:Q_B2I + 4] = vec.quat_from_dcm(vec.mat_mul(c_n2b, c_i2n))
            w_ni_n = vec.add3(earth.transport_rate_ned(self.lat, h, v_n[0], v_n[1]),
                              vec.mat_vec(c_e2n, (0.0, 0.0, OMEGA_EARTH)))
            w_ni_b = vec.mat_vec(c_n2b, w_ni_n)
            x[W_BI_B:W_BI_B + 3] = vec.add3((p, q, r), w_ni_b)
        x[MASS] = self.mass
        x[CTRL:CTRL + 5] = (delta[0], delta[1], delta[2], delta[3], delta[3])
        return x, c_n2b, w_ni_b

    def derivative(self, xi, u):
        """ξ̇ = f(ξ, u) on the compiled model (module docstring)."""
        xi = np.asarray(xi, dtype=float)
        x, c_n2b, w_ni_b = self.state(xi, u)
        d, out = _body_derivatives(x, self.aircraft, self.core)
        ub, vb, wb = out.v_air_b
        speed = math.sqrt(ub * ub + vb * vb + wb * wb)
        udot, vdot, wdot = d[0], d[1], d[2]
        vdot_speed = (ub * udot + vb * vdot + wb * wdot) / speed
        uw2 = ub * ub + wb * wb
        alpha_dot = (ub * wdot - wb * udot) / uw2
        beta_dot = (vdot * speed - vb * vdot_speed) / (speed * math.sqrt(uw2))
        p, q, r = xi[3:6]
        rate_dot = vec.add3(tuple(d[3:6]), vec.cross3((p, q, r), w_ni_b))
        phi, theta = xi[6], xi[7]
        sf, cf = math.sin(phi), math.cos(phi)
        qr = q * sf + r * cf
        euler_dot = (p + qr * math.tan(theta), q * cf - r * sf, qr / math.cos(theta))
        h_dot = -vec.mat_t_vec(c_n2b, out.v_air_b)[2]
        f = [vdot_speed, alpha_dot, beta_dot, *rate_dot, *euler_dot, h_dot]
        if self.servos:
            cmd = np.zeros(N_CMD)
            cmd[U_CTRL:U_CTRL + 5] = (u[0], u[1], u[2], u[3], u[3])
            dx = np.zeros(N_STATE)
            rhs_aircraft(0.0, x, cmd, self.aircraft, self.core, dx)
            f += [dx[CTRL], dx[CTRL + 1], dx[CTRL + 2], dx[CTRL + 3]]
        return np.array(f)


# --------------------------------------------------------------------------- Jacobians


def jacobians(model, eps):
    """(A, B) of ``model`` at its trim by central differences with steps ±eps·s_k."""
    x0, u0 = model.x0, model.u0
    sx = step_scales(model.states, model.trim.airspeed)
    su = step_scales(model.inputs, model.trim.airspeed)
    n, m = len(x0), len(u0)
    a, b = np.empty((n, n)), np.empty((n, m))
    for k in range(n):
        dx = np.zeros(n)
        dx[k] = eps * sx[k]
        a[:, k] = (model.derivative(x0 + dx, u0) - model.derivative(x0 - dx, u0)) / (2.0 * dx[k])
    for k in range(m):
        du = np.zeros(m)
        du[k] = eps * su[k]
        b[:, k] = (model.derivative(x0, u0 + du) - model.derivative(x0, u0 - du)) / (2.0 * du[k])
    return a, b


@dataclass
class Linearisation:
    """ẋ = A x + B u about a trim, in the named local-level states (module docstring), SI."""
    a: np.ndarray
    b: np.ndarray
    states: tuple
    inputs: tuple
    trim: object                    # bellerophon.flight.trim.Trim
    flat_earth: bool
    gravity: float                  # [m/s²] at the trim
    f0: np.ndarray                  # ξ̇ at the trim (the equilibrium residual)
    mach: float
    step_check: float               # largest |A(ε1) − A(ε2)|, B likewise, scaled, relative to the largest entry
    a_check: np.ndarray = field(repr=False, default=None)
    b_check: np.ndarray = field(repr=False, default=None)

    def index(self, name):
        return self.states.index(name)


def _scaled(mat, row_scale, col_scale):
    return mat * col_scale[None, :] / row_scale[:, None]


def linearise(vehicle, trim_result=None, servos=True, eps=EPS_STEPS):
    """Linearise an aircraft vehicle about its trim (``trim_result``, or :func:`bellerophon.flight.trim.trim`
    at its [initial] airspeed and height). A launcher is an :class:`InputError`: its frozen-time
    slices are :func:`bellerophon.linear.tvc_loop.linearize`'s."""
    if vehicle.kind != "aircraft":
        raise InputError(vehicle.source, "kind",
                         "an aircraft (kind = \"aircraft\"); a launcher's linearisation is at times of its "
                         "ascent: bellerophon modes --at-s T, bellerophon margins")
    if trim_result is None:
        trim_result = trim(vehicle)
    model = LocalModel(vehicle, trim_result, servos)
    a, b = jacobians(model, eps[0])
    a2, b2 = jacobians(model, eps[1])
    sx = step_scales(model.states, trim_result.airspeed)
    su = step_scales(model.inputs, trim_result.airspeed)
    sa, sa2 = _scaled(a, sx, sx), _scaled(a2, sx, sx)
    sb, sb2 = _scaled(b, sx, su), _scaled(b2, sx, su)
    check = max(np.max(np.abs(sa - sa2)) / np.max(np.abs(sa)), np.max(np.abs(sb - sb2)) / np.max(np.abs(sb)))
    x, _, _ = model.state(model.x0, model.u0)
    mach = evaluate_aircraft(0.0, x, model.aircraft, model.core).mach
    if model.flat:
        g = model.env.gravity_fixed if model.env.gravity_model == earth.GRAVITY_CONSTANT else \
            earth.normal_gravity(model.lat, trim_result.alt)
    else:
        g = float(np.linalg.norm(earth.gravity(tuple(x[R_ECI:R_ECI + 3]), model.env.gravity_model)))
    return Linearisation(a=a, b=b, states=model.states, inputs=model.inputs, trim=trim_result,
                         flat_earth=model.flat, gravity=g, mach=float(mach), f0=model.derivative(model.x0, model.u0),
                         step_check=float(check), a_check=a2, b_check=b2)
