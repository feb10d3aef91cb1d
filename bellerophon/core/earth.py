"""WGS84 geodesy, the ECI / ECEF / NED frames, and gravity (point mass and J2).

Frames (docs/model.md §0, the vocabulary of every ``core`` name):

* ``eci`` (rotation code ``i``): Earth-centred inertial, z the spin axis; it coincides
  with ECEF at Greenwich angle θ = 0. Precession, nutation and polar motion are
  neglected: precession (50″/year) turns the axes by ~1e-9 rad during an ascent.
* ``ecef`` (``e``): WGS84 Earth-fixed, rotating at ``OMEGA_EARTH`` about z; C_i2e = R3(θ).
* ``ned`` (``n``): local geodetic north-east-down at the sub-point (geodetic latitude
  φ, longitude λ); z down along the ellipsoid normal.

Models: WGS84 ellipsoid (NIMA TR8350.2), valid at any height; ECEF → geodetic by
Bowring's iteration (2 passes; round trip within 1e-15 rad and 1e-8 m, the rounding
of the coordinates, for −5 … 1000 km at all latitudes); gravity −μ r/|r|³ plus the J2
zonal term (J2 of EGM96/EGM2008, R = a).
Gravity is gravitational acceleration only (no centrifugal term); because J2 is
axisymmetric about z, the same formulas hold in ECI and ECEF components.

Units: SI — m, m/s, rad, rad/s, m/s². Sources: docs/model.md §2.2 (geodetic → ECEF),
§2.3 (Bowring), §2.4 (C_NE, transport rate), §2.5 (ECI ↔ ECEF), §4 (gravity).
"""
import math

from ..constants import J2_EARTH, MU_EARTH, OMEGA_EARTH, WGS84_A, WGS84_B, WGS84_E2, WGS84_EP2, WGS84_F
from ._jit import njit, njit_entry
from .model_ids import (FLAT_EARTH_GRAVITY, GRAVITY_CONSTANT, GRAVITY_J2, GRAVITY_MODELS,  # noqa: F401 (re-exported)
                        GRAVITY_NONE, GRAVITY_NORMAL, GRAVITY_POINT)
from .vec import mat_t_vec, mat_vec, norm3, rot3


NORMAL_GRAVITY_EQUATOR = 9.7803253359   # γ_e [m/s²], WGS84 (NIMA TR8350.2 §4.2)
NORMAL_GRAVITY_K = 0.00193185265241     # Somigliana constant k
NORMAL_GRAVITY_M = 0.00344978650684     # m = ω² a² b / GM


@njit
def prime_vertical_radius(lat):
    """N(φ) = a / √(1 − e² sin²φ) (docs/model.md §2.2) [m]."""
    s = math.sin(lat)
    return WGS84_A / math.sqrt(1.0 - WGS84_E2 * s * s)


@njit
def meridian_radius(lat):
    """M(φ) = a (1 − e²) / (1 − e² sin²φ)^(3/2) (docs/model.md §2.4) [m]."""
    s = math.sin(lat)
    return WGS84_A * (1.0 - WGS84_E2) / (1.0 - WGS84_E2 * s * s) ** 1.5


@njit
def normal_gravity(lat, h):
    """WGS84 normal gravity magnitude [m/s²] at geodetic latitude ``lat`` and height ``h``:
    Somigliana γ(φ) = γ_e (1 + k sin²φ)/√(1 − e² sin²φ) times the second-order height series
    1 − (2/a)(1 + f + m − 2f sin²φ) h + (3/a²) h² (NIMA TR8350.2 eqs. 4-1, 4-3)."""
    s2 = math.sin(lat) ** 2
    gamma = NORMAL_GRAVITY_EQUATOR * (1.0 + NORMAL_GRAVITY_K * s2) / math.sqrt(1.0 - WGS84_E2 * s2)
    return gamma * (1.0 - 2.0 / WGS84_A * (1.0 + WGS84_F + NORMAL_GRAVITY_M - 2.0 * WGS84_F * s2) * h
                    + 3.0 / (WGS84_A * WGS84_A) * h * h)


@njit_entry
def geodetic_to_ecef(lat, lon, h):
    """ECEF position [m] of geodetic latitude, longitude [rad] and height h [m] (docs/model.md §2.2)."""
    n = prime_vertical_radius(lat)
    c = math.cos(lat)
    return ((n + h) * c * math.cos(lon), (n + h) * c * math.sin(lon),
            (n * (1.0 - WGS84_E2) + h) * math.sin(lat))


@njit_entry
def ecef_to_geodetic(r_ecef):
    """(lat [rad], lon [rad], h [m]) of an ECEF position by Bowring's iteration (docs/model.md §2.3).

    φ = atan2(z + e'² b sin³β, p − e² a cos³β), β = atan2((1 − f) sinφ, cosφ), two passes
    (latitude error < 3e-16 rad, height error < 3e-9 m for 0–1000 km at all latitudes; one pass
    leaves 9e-10 rad);
    h = p cosφ + z sinφ − a²/N holds at all latitudes. On the axis (p = 0): φ = ±π/2, h = |z| − b.
    """
    x, y, z = r_ecef[0], r_ecef[1], r_ecef[2]
    p = math.hypot(x, y)
    lon = math.atan2(y, x)
    if p == 0.0:
        return math.copysign(0.5 * math.pi, z), lon, abs(z) - WGS84_B
    num, den, _, _, h = _bowring(p, z)
    return math.atan2(num, den), lon, h


@njit
def _bowring(p, z):
    """Bowring's two passes for p = √(x² + y²) > 0 (:func:`ecef_to_geodetic`): (num, den, sin φ,
    cos φ, h) with φ = atan2(num, den). Written with sines and cosines only (no trigonometric
    calls): each pass evaluates the two atan2 of the iteration through their arguments, normalised."""
    sb, cb = z, (1.0 - WGS84_F) * p
    nb = math.sqrt(sb * sb + cb * cb)
    sb, cb = sb / nb, cb / nb
    for _ in range(2):
        num = z + WGS84_EP2 * WGS84_B * sb * sb * sb
        den = p - WGS84_E2 * WGS84_A * cb * cb * cb
        nl = math.sqrt(num * num + den * den)
        sl, cl = num / nl, den / nl
        sb, cb = (1.0 - WGS84_F) * sl, cl
        nb = math.sqrt(sb * sb + cb * cb)
        sb, cb = sb / nb, cb / nb
    h = p * cl + z * sl - WGS84_A * math.sqrt(1.0 - WGS84_E2 * sl * sl)     # a²/N(φ)
    return num, den, sl, cl, h


@njit
def geodetic_frame(r_ecef):
    """(C_e2n, h [m]) of an ECEF position: its NED frame (:func:`dcm_ecef2ned`) and geodetic
    height, from the sines and cosines Bowring's iteration ends with (sin λ = y/p, cos λ = x/p),
    without the angles: no atan2, sin or cos. On the axis, the frame of λ = 0."""
    x, y, z = r_ecef[0], r_ecef[1], r_ecef[2]
    p = math.hypot(x, y)
    if p == 0.0:
        return ned_rows(math.copysign(1.0, z), 0.0, 0.0, 1.0), abs(z) - WGS84_B
    _, _, sl, cl, h = _bowring(p, z)
    return ned_rows(sl, cl, y / p, x / p), h


@njit_entry
def dcm_ecef2ned(lat, lon):
    """C_e2n = C_NE(φ, λ) = R2(−φ − π/2) R3(λ), rows N, E, D in ECEF (docs/model.md §2.4)."""
    return ned_rows(math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon))


@njit
def ned_rows(sp, cp, sl, cl):
    """:func:`dcm_ecef2ned` from sin φ, cos φ, sin λ, cos λ."""
    return ((-sp * cl, -sp * sl, cp),
            (-sl, cl, 0.0),
            (-cp * cl, -cp * sl, -sp))


@njit_entry
def dcm_eci2ecef(theta):
    """C_i2e = R3(θ), θ the Greenwich angle [rad] (docs/model.md §2.5)."""
    return rot3(theta)


@njit_entry
def eci_to_ecef_position(r_eci, theta):
    """r_ecef = C_i2e r_eci [m] (docs/model.md §2.5)."""
    return mat_vec(rot3(theta), r_eci)


@njit_entry
def ecef_to_eci_position(r_ecef, theta):
    """r_eci = C_i2eᵀ r_ecef [m] (docs/model.md §2.5)."""
    return mat_t_vec(rot3(theta), r_ecef)


@njit_entry
def ecef_velocity(r_eci, v_eci, theta):
    """Earth-relative velocity, ECEF axes: v_ecef = C_i2e (v_eci − w_e × r_eci) [m/s] (docs/model.md §2.5)."""
    return mat_vec(rot3(theta), (v_eci[0] + OMEGA_EARTH * r_eci[1], v_eci[1] - OMEGA_EARTH * r_eci[0],
                                 v_eci[2]))


@njit_entry
def eci_velocity(r_ecef, v_ecef, theta):
    """Inertial velocity, ECI axes: v_eci = C_i2eᵀ (v_ecef + w_e × r_ecef) [m/s] (docs/model.md §2.5)."""
    return mat_t_vec(rot3(theta), (v_ecef[0] - OMEGA_EARTH * r_ecef[1], v_ecef[1] + OMEGA_EARTH * r_ecef[0],
                                   v_ecef[2]))


@njit_entry
def transport_rate_ned(lat, h, v_north, v_east):
    """w_ne_n, rate of NED wrt ECEF in NED axes [rad/s] (docs/model.md §2.4).

    [V_E/(N + h), −V_N/(M + h), −V_E tanφ/(N + h)] = [λ̇ cosφ, −φ̇, −λ̇ sinφ]; singular at the poles.
    """
    rn = prime_vertical_radius(lat) + h
    return v_east / rn, -v_north / (meridian_radius(lat) + h), -v_east * math.tan(lat) / rn


@njit
def gravity_point(r):
    """Point-mass gravitational acceleration −μ r/|r|³ [m/s²] (docs/model.md §4); ECI or ECEF."""
    rm = norm3(r)
    k = -MU_EARTH / (rm * rm * rm)
    return k * r[0], k * r[1], k * r[2]


@njit
def gravity_j2(r):
    """Point mass plus J2 [m/s²] (docs/model.md §4); components in any frame with z the spin axis.

    k = 1.5 J2 μ R²/|r|⁵, ζ = 5 z²/|r|²: g_xy = −μ r_xy/|r|³ − k r_xy (1 − ζ), g_z = −μ z/|r|³ − k z (3 − ζ).
    """
    r2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2]
    rm = math.sqrt(r2)
    k0 = -MU_EARTH / (r2 * rm)
    k = 1.5 * J2_EARTH * MU_EARTH * WGS84_A * WGS84_A / (r2 * r2 * rm)
    zeta = 5.0 * r[2] * r[2] / r2
    kxy = k0 - k * (1.0 - zeta)
    return kxy * r[0], kxy * r[1], (k0 - k * (3.0 - zeta)) * r[2]


@njit_entry
def gravity(r, model):
    """Gravitational acceleration [m/s²] by model code (docs/model.md §4): GRAVITY_POINT,
    GRAVITY_J2, or GRAVITY_NONE (zero: for verification cases such as thrust-only flight)."""
    if model == GRAVITY_J2:
        return gravity_j2(r)
    if model == GRAVITY_POINT:
        return gravity_point(r)
    return (0.0, 0.0, 0.0)
