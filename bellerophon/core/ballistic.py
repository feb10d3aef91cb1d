"""Spent stages and the fairing after separation: point-mass ballistic flight to the ground.

Model (docs/model.md §6.3): a point of mass m with a constant drag area C_D·A, no lift and no
attitude, flown in the Earth-fixed frame (ECEF, r and v Earth-relative),

    r̈ = g(r) − 2 ω_e × v − ω_e × (ω_e × r) − ½ ρ |v_air| v_air C_D A / m,      v_air = v − C_EN v_wind,N

the ECI equation r̈_I = g − ½ρ|v_air|v_air C_D A/m seen from the rotating Earth, with the flight's
gravity model (§4: ``earth.gravity``; J2 is axisymmetric, so the same in ECEF), the flight's
atmosphere and density scale and its wind (``dynamics.wind_ecef``, §7.1, §7.4). As in the 6DOF,
the air is not evaluated above ``environment.aero_off_alt_km``. In this frame the air is at rest
but for the wind, so a body near its terminal speed is near an equilibrium (r̈ ≈ 0); in ECI it
would turn with the Earth, which an integrator that takes the drag relaxation as instantaneous
(below) would lag by ω_e² r/λ.

Integration: the exponential fourth-order Runge–Kutta method ETDRK4 (Cox and Matthews, J. Comput.
Phys. 176, 2002, eq. 26) on y = (r, v), ẏ = L y + N(y), with the linear part

    L = [[0, I], [0, J]],   J = ∂a/∂v = −(λ/2) (I + û ûᵀ),   λ = ρ |v_air| C_D A/m,  û = v_air/|v_air|,

and N = (0, a − J v); û is taken at the start of the step and λ at its middle, extrapolated from
the drag rates at the starts of this step and the one before (the mean Jacobian over the step
is what the method's stiff limit needs). J has the eigenvalue −λ along û and −λ/2 across it,
so every function of hL the method needs has a closed form: φ_k(hL) = [[I/k!, h φ_{k+1}(hJ)],
[0, φ_k(hJ)]] with F(hJ) x = F(−hλ/2) x + (F(−hλ) − F(−hλ/2)) (û·x) û (:func:`phi_functions`,
:func:`_of_j`). The drag relaxation towards the terminal speed, the stiff part (λ up to 1.5/s
for the B1 bodies near the ground, where classical RK4 is stable only for h < 2.79/λ), is
thereby integrated exactly and the steps are limited by accuracy alone; without drag (J = 0)
the method is an explicit fourth-order Runge–Kutta method for r̈ = g(r).

Step size: adaptive. A step's error estimate is its difference to the second-order solution
from the same stages, e^{hL} y + h φ₁(hL) N(y) + h φ₂(hL) (N(y_c) − N(y)) (Cox and Matthews'
ETD2RK with stage c as the predictor): Δ = 2h (φ₂ − 2φ₃)(hL) (N_a + N_b − N_y − N_c). A step is
accepted when |Δr| ≤ ``accuracy.position_tol``, |Δv| ≤ ``accuracy.velocity_tol`` and the drag
rate at its end (stage c) is within :data:`JACOBIAN_DRIFT`/h of the λ it was flown with; with e
the largest of the three ratios, the next step is h·min(:data:`GROWTH`, 0.9 e^(−1/3)) (the
estimate is O(h³)), at most ``accuracy.max_step``; a rejected step is flown again at
h·max(:data:`SHRINK`, 0.9 e^(−1/3)). Where the drag is felt (above :data:`DRAG_FELT`) a step
climbs or descends at most :data:`MAX_DESCENT`. The first step is :data:`FIRST_STEP`. With
:data:`ACCURACY` the B1 bodies of a dispersed campaign (120 of them) land within 0.75 m and
0.009 s of a 0.05 s classical RK4 integration in ECI, in about 160 steps each, against 1.0 m,
0.004 s and 900 steps for the 2 s RK4 grid this replaced: tens of seconds in the vacuum arc,
about one in the deceleration at 40–70 km, up to ten near the ground.

The release state (ECI, at the separation) is turned into ECEF at its time, θ = θ_g0 + ω_e t.

Impact: the first step that ends below geodetic height 0 (WGS84) holds the impact. Its time is
found by bisection (40 halvings: 1e-12 of the step) on the geodetic height of the cubic Hermite
interpolant of the step's end states (r, v); the state at that time is then one step of that
length from the start of the step. The remaining height (the interpolant's error) is returned
as ``alt_end``. A point with |r| ≥ a is outside the ellipsoid, so the geodetic height is only
computed below the equatorial radius.

Budget: at most ``max_time`` seconds after release (``NO_IMPACT`` after that). A body whose
Keplerian periapsis is more than :data:`ORBIT_MARGIN` above the air (above ``aero_off_alt``)
is never integrated: no drag reaches it and gravity alone keeps it off the ground (``IN_ORBIT``;
exact for point gravity, and J2 moves the osculating periapsis by far less than the margin).
A drag rate above :data:`MAX_DRAG_RATE` (a terminal speed 2g/λ below 2 cm/s) is a body that
floats rather than falls (``TOO_STIFF``).

Units: SI — m, m/s, s, kg, m², rad.
"""
import math
from typing import NamedTuple

from ..constants import MU_EARTH, OMEGA_EARTH, WGS84_A
from ._jit import njit, njit_entry
from .atmosphere import atmosphere
from .dynamics import wind_ecef
from .earth import GRAVITY_NONE, ecef_velocity, ecef_to_geodetic, eci_to_ecef_position, geodetic_frame, gravity
from .orbit import orbit_elements
from .vec import add3, dot3, norm3, sub3


class Accuracy(NamedTuple):
    """Step-size control of :func:`fly_to_impact` (module docstring)."""
    position_tol: float     # largest position error estimate of a step [m]
    velocity_tol: float     # largest velocity error estimate of a step [m/s]
    max_step: float         # longest step [s]


ACCURACY = Accuracy(1.0, 0.3, 60.0)
"""The spent bodies' accuracy (flight/footprint.py)."""
FIRST_STEP = 2.0
"""Length of the first step [s]; the controller adapts it from there."""
GROWTH = 3.0
"""Largest ratio of a step to the one before it."""
SHRINK = 0.2
"""Smallest ratio of a retried step to the rejected one."""
ORBIT_MARGIN = 50e3
"""Periapsis above aero_off_alt by more than this: the body never lands (not integrated) [m]."""
MAX_DRAG_RATE = 1000.0
"""Largest drag rate λ [1/s]: above it (a terminal speed below 2 cm/s) the flight ends as ``TOO_STIFF``."""
MAX_DESCENT = 2e3
"""Largest climb or descent of one step where the drag counts (above :data:`DRAG_FELT`) [m], under
a third of a density scale height (~7 km): there the drag changes e-fold over a scale height,
which the error estimate misjudges (B1-like bodies land up to 5 m off without this limit, under
0.8 m with it)."""
DRAG_FELT = 0.01
"""Drag deceleration ½ λ |v_air| [m/s²] from which :data:`MAX_DESCENT` holds."""
JACOBIAN_DRIFT = 0.1
"""Largest h |λ(t + h) − λ_J| of a step, λ_J the drag rate its Jacobian was taken with: the fixed
Jacobian stays close to the true one (near the terminal speed, where λ drifts as the air thickens,
this sets the step: 9 s near the ground for the B1 bodies, and the impact time to 0.01 s)."""
BISECTIONS = 40
"""Halvings of the last step in the search for the impact time (2⁻⁴⁰ of the step)."""
_PHI4_SERIES = 15
"""Terms of the series of φ₄ for |z| < 1 (the last one below 1/18! = 2e-16 of φ₄(0))."""
_RECIPROCALS = tuple(1.0 / (j + 5) for j in range(_PHI4_SERIES))
"""1/(j + 5): the series' Horner factors, multiplied rather than divided."""

LANDED = 0          # impact found
IN_ORBIT = 1        # periapsis above the air: never lands
NO_IMPACT = 2       # max_time after release without reaching the ground
NON_FINITE = 3      # the state went NaN or infinite, or the inputs are not a body
TOO_STIFF = 4       # drag rate above MAX_DRAG_RATE: the body floats rather than falls


@njit
def acceleration(r, v, k_drag, env, data):
    """(acceleration [m/s²], drag rate λ = ρ|v_air|k_drag [1/s], û = v_air/|v_air|, |v_air| [m/s]) at
    the ECEF position r [m] and Earth-relative velocity v [m/s] (module docstring).

    ``k_drag`` = C_D A/m [m²/kg]; 0 gives gravity alone (the air is then not evaluated, λ = 0, û = 0).
    """
    g = gravity(r, env.gravity_model)
    w2, w = OMEGA_EARTH * OMEGA_EARTH, 2.0 * OMEGA_EARTH          # Coriolis −2ω × v, centrifugal ω² r_xy
    a = (g[0] + w * v[1] + w2 * r[0], g[1] - w * v[0] + w2 * r[1], g[2])
    if k_drag > 0.0 and norm3(r) - WGS84_A < env.aero_off_alt:
        c_e2n, alt = geodetic_frame(r)
        density = atmosphere(alt, env.atmosphere_model)[2] * env.density_scale
        if alt < env.aero_off_alt and density > 0.0:
            wind = wind_ecef(c_e2n, alt, env, data)
            va = (v[0] - wind[0], v[1] - wind[1], v[2] - wind[2])
            speed = norm3(va)
            if speed > 0.0:
                rate = density * speed * k_drag
                s = -0.5 * rate
                return ((a[0] + s * va[0], a[1] + s * va[1], a[2] + s * va[2]), rate,
                        (va[0] / speed, va[1] / speed, va[2] / speed), speed)
    return a, 0.0, (0.0, 0.0, 0.0), 0.0


@njit
def phi_functions(z):
    """(e^z, φ₁(z), φ₂(z), φ₃(z), φ₄(z)) for real z ≤ 0, φ_k(z) = Σ_j z^j/(j + k)!.

    |z| < 1: φ₄ by its series, then φ_{k−1} = z φ_k + 1/(k−1)! downwards (no cancellation);
    else e^z, then φ_{k+1} = (φ_k − 1/k!)/z upwards (φ₁ from expm1).
    """
    if z == 0.0:                                      # no drag: the step is the explicit method
        return 1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0
    if z > -1.0:
        p4 = 0.0
        for j in range(_PHI4_SERIES - 1, -1, -1):        # Horner: Σ z^j 4!/(j + 4)! / 4!
            p4 = 1.0 + p4 * z * _RECIPROCALS[j]
        p4 /= 24.0
        p3 = z * p4 + 1.0 / 6.0
        p2 = z * p3 + 0.5
        p1 = z * p2 + 1.0
        return z * p1 + 1.0, p1, p2, p3, p4
    p1 = math.expm1(z) / z
    p2 = (p1 - 1.0) / z
    p3 = (p2 - 0.5) / z
    return math.exp(z), p1, p2, p3, (p3 - 1.0 / 6.0) / z


@njit
def _of_j(f_across, f_along, u, x):
    """F(hJ) x = f_across x + (f_along − f_across)(û·x) û for F(hJ) = F(−hλ/2) across û, F(−hλ) along."""
    d = (f_along - f_across) * dot3(u, x)
    return (f_across * x[0] + d * u[0], f_across * x[1] + d * u[1], f_across * x[2] + d * u[2])


@njit
def _n(r, v, rate, u, k_drag, env, data):
    """(N's velocity part a(r, v) − J v, J the step's drag Jacobian (λ, û); the drag rate at (r, v))."""
    a, rate_here, _, _ = acceleration(r, v, k_drag, env, data)
    jv = _of_j(-0.5 * rate, -rate, u, v)
    return sub3(a, jv), rate_here


@njit
def _half(r, v, n, c, half_across, half_along, u):
    """(r, v) after c = h/2 of ẏ = L y + (0, n) with n constant: (r + c φ₁ v + c² φ₂ n, e v + c φ₁ n)."""
    e_x, p1_x, p2_x = half_across[0], half_across[1], half_across[2]
    e_a, p1_a, p2_a = half_along[0], half_along[1], half_along[2]
    r_new = add3(add3(r, _of_j(c * p1_x, c * p1_a, u, v)), _of_j(c * c * p2_x, c * c * p2_a, u, n))
    v_new = add3(_of_j(e_x, e_a, u, v), _of_j(c * p1_x, c * p1_a, u, n))
    return r_new, v_new


@njit
def etd_step(r, v, h, a1, rate, u, k_drag, env, data):
    """One ETDRK4 step of length h from (r, v) (module docstring), given the acceleration a1 at its
    start and the drag rate λ and direction û of its Jacobian: (r, v) at t + h, the error estimate
    (|Δr|, |Δv|) and h |λ_c − λ|, λ_c the drag rate at stage c (the end of the step)."""
    quarter = phi_functions(-0.25 * h * rate)      # across û over h/2
    half = phi_functions(-0.5 * h * rate)          # along û over h/2, across over h
    full = phi_functions(-h * rate)                # along û over h
    c = 0.5 * h
    jv = _of_j(-0.5 * rate, -rate, u, v)
    n_y = sub3(a1, jv)
    r_a, v_a = _half(r, v, n_y, c, quarter, half, u)
    n_a, _ = _n(r_a, v_a, rate, u, k_drag, env, data)
    r_b, v_b = _half(r, v, n_a, c, quarter, half, u)
    n_b, _ = _n(r_b, v_b, rate, u, k_drag, env, data)
    r_c, v_c = _half(r_a, v_a, (2.0 * n_b[0] - n_y[0], 2.0 * n_b[1] - n_y[1], 2.0 * n_b[2] - n_y[2]),
                     c, quarter, half, u)
    n_c, rate_c = _n(r_c, v_c, rate, u, k_drag, env, data)
    e_x, p1_x, p2_x, p3_x, p4_x = half
    e_a, p1_a, p2_a, p3_a, p4_a = full
    h2 = h * h
    n_ab = add3(n_a, n_b)
    v_new = add3(add3(_of_j(e_x, e_a, u, v),
                      _of_j(h * (p1_x - 3.0 * p2_x + 4.0 * p3_x), h * (p1_a - 3.0 * p2_a + 4.0 * p3_a), u, n_y)),
                 add3(_of_j(2.0 * h * (p2_x - 2.0 * p3_x), 2.0 * h * (p2_a - 2.0 * p3_a), u, n_ab),
                      _of_j(h * (4.0 * p3_x - p2_x), h * (4.0 * p3_a - p2_a), u, n_c)))
    r_new = add3(add3(add3(r, _of_j(h * p1_x, h * p1_a, u, v)),
                      _of_j(h2 * (p2_x - 3.0 * p3_x + 4.0 * p4_x), h2 * (p2_a - 3.0 * p3_a + 4.0 * p4_a), u, n_y)),
                 add3(_of_j(2.0 * h2 * (p3_x - 2.0 * p4_x), 2.0 * h2 * (p3_a - 2.0 * p4_a), u, n_ab),
                      _of_j(h2 * (4.0 * p4_x - p3_x), h2 * (4.0 * p4_a - p3_a), u, n_c)))
    d = sub3(sub3(n_ab, n_y), n_c)
    dr = norm3(_of_j(2.0 * h2 * (p3_x - 2.0 * p4_x), 2.0 * h2 * (p3_a - 2.0 * p4_a), u, d))
    dv = norm3(_of_j(2.0 * h * (p2_x - 2.0 * p3_x), 2.0 * h * (p2_a - 2.0 * p3_a), u, d))
    return r_new, v_new, dr, dv, h * abs(rate_c - rate)


@njit
def height(r):
    """Geodetic height [m] of an ECEF (or ECI: the height does not depend on the Greenwich angle) position."""
    return ecef_to_geodetic(r)[2]


@njit
def hermite(r0, v0, r1, v1, h, s):
    """Cubic Hermite position at the fraction s ∈ [0, 1] of a step of length h."""
    s2 = s * s
    s3 = s2 * s
    c0, c1 = 2.0 * s3 - 3.0 * s2 + 1.0, (s3 - 2.0 * s2 + s) * h
    c2, c3 = -2.0 * s3 + 3.0 * s2, (s3 - s2) * h
    return (c0 * r0[0] + c1 * v0[0] + c2 * r1[0] + c3 * v1[0],
            c0 * r0[1] + c1 * v0[1] + c2 * r1[1] + c3 * v1[1],
            c0 * r0[2] + c1 * v0[2] + c2 * r1[2] + c3 * v1[2])


@njit
def _impact(t, r, v):
    """(t, lat, lon, Earth-relative speed, geodetic height) of an ECEF state."""
    lat, lon, alt = ecef_to_geodetic(r)
    return t, lat, lon, norm3(v), alt


@njit
def _finite(r, v):
    return (math.isfinite(r[0]) and math.isfinite(r[1]) and math.isfinite(r[2])
            and math.isfinite(v[0]) and math.isfinite(v[1]) and math.isfinite(v[2]))


@njit_entry
def fly_to_impact(t0, r0, v0, mass, drag_area, accuracy, max_time, env, data):
    """Fly a body released at (t0, r0, v0) [s, m, m/s, ECI] to the ground.

    ``mass`` [kg], ``drag_area`` = C_D·A [m²], ``accuracy`` the step control (:class:`Accuracy`,
    :data:`ACCURACY`), ``max_time`` the longest flight after release [s]; ``env``, ``data``: the
    flight's :class:`~bellerophon.params.types.Environment` and table pool.

    Returns (status, t, lat, lon, speed, alt_end, steps): status ``LANDED`` with the impact time
    [s], geodetic latitude and longitude (−π..π) [rad], Earth-relative speed [m/s] and the
    residual geodetic height of the impact state [m]; otherwise (``IN_ORBIT``, ``NO_IMPACT``,
    ``NON_FINITE``, also for a mass that is not positive, a drag area that is negative or not
    finite or an accuracy that is not positive, ``TOO_STIFF``) NaN impact values and ``alt_end``
    the height where the flight stopped. ``steps``: accepted steps (rejected ones not counted).
    """
    nan = math.nan
    if not (mass > 0.0 and 0.0 <= drag_area < math.inf and accuracy.position_tol > 0.0
            and accuracy.velocity_tol > 0.0 and accuracy.max_step > 0.0):
        return NON_FINITE, nan, nan, nan, nan, nan, 0
    k_drag = drag_area / mass
    r0, v0 = (float(r0[0]), float(r0[1]), float(r0[2])), (float(v0[0]), float(v0[1]), float(v0[2]))
    theta = env.greenwich_angle + OMEGA_EARTH * t0
    r, v = eci_to_ecef_position(r0, theta), ecef_velocity(r0, v0, theta)
    if height(r) <= 0.0:
        t, lat, lon, speed, alt = _impact(t0, r, v)
        return LANDED, t, lat, lon, speed, alt, 0
    r_periapsis = orbit_elements(r0, v0, MU_EARTH)[6]
    if env.gravity_model != GRAVITY_NONE and r_periapsis - WGS84_A > env.aero_off_alt + ORBIT_MARGIN:
        return IN_ORBIT, nan, nan, nan, nan, height(r), 0
    t_end = t0 + max_time
    t, h = t0, min(FIRST_STEP, accuracy.max_step)
    steps = 0
    rate_before, h_before = 0.0, 1.0               # λ at the start of the last step, its length
    while t < t_end:
        a1, rate, u, air_speed = acceleration(r, v, k_drag, env, data)
        if rate > MAX_DRAG_RATE:
            return TOO_STIFF, nan, nan, nan, nan, height(r), steps
        rate_slope = (rate - rate_before) / h_before if rate_before > 0.0 else 0.0     # dλ/dt [1/s²]
        h = min(h, t_end - t)
        if 0.5 * rate * air_speed > DRAG_FELT:      # where the drag counts: descend at most MAX_DESCENT
            h = min(h, MAX_DESCENT * norm3(r) / max(abs(r[0] * v[0] + r[1] * v[1] + r[2] * v[2]), 1e-300))
        while True:
            rate_j = max(0.0, rate + 0.5 * h * rate_slope) if rate > 0.0 else 0.0     # λ at mid-step
            r1, v1, dr, dv, drift = etd_step(r, v, h, a1, rate_j, u, k_drag, env, data)
            err = max(dr / accuracy.position_tol, dv / accuracy.velocity_tol, drift / JACOBIAN_DRIFT)
            if err <= 1.0 or not math.isfinite(err):
                break
            h *= max(SHRINK, 0.9 * err ** (-1.0 / 3.0))
        steps += 1
        if not _finite(r1, v1):
            return NON_FINITE, nan, nan, nan, nan, height(r), steps
        if norm3(r1) < WGS84_A and height(r1) < 0.0:
            lo, hi = 0.0, 1.0                      # height(start) >= 0 > height(end)
            for _ in range(BISECTIONS):
                mid = 0.5 * (lo + hi)
                if height(hermite(r, v, r1, v1, h, mid)) >= 0.0:
                    lo = mid
                else:
                    hi = mid
            tau = 0.5 * (lo + hi) * h
            ri, vi, _, _, _ = etd_step(r, v, tau, a1, rate_j, u, k_drag, env, data)
            t_i, lat, lon, speed, alt = _impact(t + tau, ri, vi)
            return LANDED, t_i, lat, lon, speed, alt, steps
        rate_before, h_before = rate, h
        r, v, t = r1, v1, t + h
        h = min(accuracy.max_step, h * min(GROWTH, 0.9 * max(err, 1e-12) ** (-1.0 / 3.0)))
    return NO_IMPACT, nan, nan, nan, nan, height(r), steps
