"""Keplerian (two-body) orbit elements and time to apoapsis from an inertial state.

Model: two-body problem with gravitational parameter μ; valid for any conic (ellipse,
parabola, hyperbola). Inputs are the **inertial** position and velocity (``r_eci``,
``v_eci``; never an Earth-relative velocity); angles are measured in the ECI frame,
whose z axis is the spin axis, so the inclination is relative to the equator.

Angles are computed as atan2(h·(u × w), |h| u·w), the signed angle from u to w about
the angular momentum h, which equals §9's "acos with the quadrant from e_z (ω) or
r·v (ν)" and keeps full precision near 0 and π. Degenerate cases (§9):

* equatorial orbit (i < 1e-12 or π − i < 1e-12): no node, Ω = NaN; ω is then
  measured from the ECI x axis (longitude of periapsis);
* circular orbit (e < 1e-8): ω = NaN; ν is then measured from the node (argument of
  latitude), or from the x axis if the orbit is also equatorial (true longitude);
* e ≥ 1: r_a = inf and period = NaN (a < 0 for a hyperbola, a = inf for a parabola).

Periapsis radii are never clipped: a suborbital state gives r_p below the Earth's
surface. Units: SI — m, m/s, rad, s, J/kg. Source: docs/model.md §9 (elements); for the
time to apoapsis, the eccentric anomaly from the state and Kepler's equation
M = E − e sin E (standard two-body results, e.g. Curtis, *Orbital Mechanics for
Engineering Students*, ch. 3).
"""
import math

from ._jit import njit, njit_entry
from .vec import cross3, dot3, norm3, scale3, sub3

TWO_PI = 2.0 * math.pi
ECC_CIRCULAR = 1e-8           # -, below this ω is undefined
INC_EQUATORIAL = 1e-12        # rad, within this of 0 or π the node is undefined


@njit
def _angle(h, u, w):
    """Angle from u to w about h, in [0, 2π) [rad]; u, w in the plane normal to h."""
    return math.atan2(dot3(h, cross3(u, w)), norm3(h) * dot3(u, w)) % TWO_PI


@njit_entry
def orbit_elements(r_eci, v_eci, mu):
    """Classical elements of the osculating conic (docs/model.md §9).

    Returns (sma [m], ecc, inc, raan, argp, true_anom [rad], r_periapsis [m],
    r_apoapsis [m], energy [J/kg], period [s]) with h = r × v, ε = v²/2 − μ/r,
    a = −μ/(2ε), e = (v × h)/μ − r/|r|, r_p = |h|²/(μ(1 + e)), r_a = a(1 + e), T = 2π√(a³/μ).
    """
    r = norm3(r_eci)
    h = cross3(r_eci, v_eci)
    energy = 0.5 * dot3(v_eci, v_eci) - mu / r
    sma = -mu / (2.0 * energy) if energy != 0.0 else math.inf
    e_vec = sub3(scale3(1.0 / mu, cross3(v_eci, h)), scale3(1.0 / r, r_eci))
    ecc = norm3(e_vec)
    inc = math.atan2(math.hypot(h[0], h[1]), h[2])
    r_periapsis = dot3(h, h) / (mu * (1.0 + ecc))
    if ecc < 1.0:
        r_apoapsis = sma * (1.0 + ecc)
        period = TWO_PI * math.sqrt(sma * sma * sma / mu)
    else:
        r_apoapsis = math.inf
        period = math.nan
    if inc < INC_EQUATORIAL or math.pi - inc < INC_EQUATORIAL:
        raan = math.nan
        ref = (1.0, 0.0, 0.0)
    else:
        raan = math.atan2(h[0], -h[1]) % TWO_PI      # node n = z × h = (−h_y, h_x, 0)
        ref = (-h[1], h[0], 0.0)
    if ecc < ECC_CIRCULAR:
        argp = math.nan
        true_anom = _angle(h, ref, r_eci)
    else:
        argp = _angle(h, ref, e_vec)
        true_anom = _angle(h, e_vec, r_eci)
    return sma, ecc, inc, raan, argp, true_anom, r_periapsis, r_apoapsis, energy, period


@njit
def time_to_apoapsis(r_eci, v_eci, mu):
    """Time until the next apoapsis of the Keplerian ellipse [s]; inf when e >= 1 (ε >= 0).

    From the state: e cos E = 1 − r/a, e sin E = r·v/√(μ a), M = E − e sin E, and
    Δt = ((π − M) mod 2π)/n with n = √(μ/a³). Arbitrary in [0, T) for a circular orbit.
    """
    r = norm3(r_eci)
    energy = 0.5 * dot3(v_eci, v_eci) - mu / r
    if energy >= 0.0:
        return math.inf
    sma = -mu / (2.0 * energy)
    e_cos = 1.0 - r / sma
    e_sin = dot3(r_eci, v_eci) / math.sqrt(mu * sma)
    mean_anom = math.atan2(e_sin, e_cos) - e_sin
    return ((math.pi - mean_anom) % TWO_PI) / math.sqrt(mu / (sma * sma * sma))
