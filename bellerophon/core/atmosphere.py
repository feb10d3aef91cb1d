"""U.S. Standard Atmosphere 1976: temperature, pressure, density and speed of sound.

Source: U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562 (also NASA-TM-X-74335),
NOAA/NASA/USAF, U.S. Government Printing Office, Washington D.C., 1976.

* 0 – 84.852 km geopotential (0 – 86 km geometric): the seven layers of the standard,
  linear in molecular-scale temperature T_M versus geopotential height H. Base pressures
  follow from P0 by continuity and are computed at import. Below H = 0 the first layer
  is extrapolated, down to H = −5 km (where the standard's tables start), where it is
  clamped.
* Above, two models selected by an integer code (names are validated Python-side):

  - ``MODEL_COESA_MATLAB`` (0): isothermal continuation of the layer at 84.852 km
    (T_M = 186.946 K, ln P linear in H), the reading of MATLAB ``atmoscoesa``'s
    "logarithmic" pressure extrapolation above its table;
  - ``MODEL_USSA1976`` (1): the 1976 upper atmosphere above 86 km geometric: kinetic
    temperature from the standard's four formulas in geometric height, and P, ρ from
    published band-wise quartic fits of ln P and ln ρ to the standard's tables
    (:func:`_upper_pressure_density`), pinned to the printed level values so that P
    and ρ are continuous at 86 km and at every band edge.

* Above 1000 km geometric P = ρ = 0 (density cutoff); T continues the model
  (186.946 K, or the exponential formula, ≈ T∞ = 1000 K).

The temperature returned below 86 km is T_M (MATLAB parity), 0.0787 K above the
kinetic temperature at 86 km; model 1 returns the kinetic temperature above 86 km.
The speed of sound is √(γ R* T / M0) throughout (undefined above 86 km in the
standard; kept for Mach-number bookkeeping).

Units: SI — geometric height z [m], geopotential height H [m'], T [K], P [Pa],
ρ [kg/m³], a [m/s]; only the upper-atmosphere fits work in kilometres internally.
"""
import math

import numpy as np

from ..constants import G0, US76_GAMMA, US76_M0, US76_P0, US76_R0, US76_R_STAR
from ._jit import njit, njit_entry
from .model_ids import ATMOSPHERE_COESA_MATLAB, ATMOSPHERE_MODELS, ATMOSPHERE_USSA1976
from .vec import segment

MODEL_COESA_MATLAB, MODEL_USSA1976, MODELS = ATMOSPHERE_COESA_MATLAB, ATMOSPHERE_USSA1976, ATMOSPHERE_MODELS

H_MIN = -5000.0               # m', lowest geopotential height of the 1976 tables
Z_UPPER = 86000.0             # m, geometric base of the 1976 upper atmosphere (model 1)
Z_TOP = 1.0e6                 # m, density cutoff: P = rho = 0 above

# Layers of the standard: base geopotential height [m'], base T_M [K], lapse rate [K/m'];
# the last layer (84.852 km) is isothermal and unbounded (model 0's continuation).
H_B = np.array([0.0, 11000.0, 20000.0, 32000.0, 47000.0, 51000.0, 71000.0, 84852.0])
T_B = np.array([288.15, 216.65, 216.65, 228.65, 270.65, 270.65, 214.65, 186.946])
L_B = np.array([-0.0065, 0.0, 0.0010, 0.0028, 0.0, -0.0028, -0.0020, 0.0])

# The standard's kinetic-temperature formulas above 86 km, converted to metres
T_7 = 186.8673                # K, isothermal 86 - 91 km
Z_8, Z_9, Z_10 = 91000.0, 110000.0, 120000.0   # m, segment bases
ELL_TC, ELL_A, ELL_SEMI = 263.1905, -76.3232, -19942.9  # K, K, m: elliptical 91 - 110 km
T_9, L_9 = 240.0, 0.012       # K, K/m: linear 110 - 120 km
T_10, T_INF = 360.0, 1000.0   # K
LAMBDA = 1.875e-5             # 1/m

# Printed level values of the standard's Table I above 86 km: geometric z [km], P [Pa],
# rho [kg/m^3]. The fits below are pinned to the levels that are band edges.
_UPPER_NODES = np.array([
    [91.0, 1.5381e-1, 2.860e-6], [100.0, 3.2011e-2, 5.604e-7], [110.0, 7.1042e-3, 9.708e-8],
    [120.0, 2.5382e-3, 2.222e-8], [130.0, 1.2505e-3, 8.152e-9], [150.0, 4.5422e-4, 2.076e-9],
    [200.0, 8.4736e-5, 2.541e-10], [300.0, 8.7704e-6, 1.916e-11], [400.0, 1.4518e-6, 2.803e-12],
    [500.0, 3.0236e-7, 5.215e-13], [600.0, 8.2130e-8, 1.137e-13], [700.0, 3.1908e-8, 3.070e-14],
    [800.0, 1.7036e-8, 1.136e-14], [900.0, 1.0873e-8, 5.759e-15], [1000.0, 7.5138e-9, 3.561e-15],
])

# Published fits of the 1976 tables, 86 - 1000 km (R. A. Braeunig, "Atmospheric Models",
# Rocket & Space Technology; the same coefficients are shipped by poliastro as its COESA76
# data, coesa76_p.dat / coesa76_rho.dat): in band k, z_k <= z < z_{k+1} with z in km,
#     ln P[Pa] = A z^4 + B z^3 + C z^2 + D z + E,   ln rho[kg/m^3] likewise.
# Rows: (A, B, C, D, E) of bands 86-91, 91-100, 100-110, 110-120, 120-150, 150-200,
# 200-300, 300-500, 500-750, 750-1000 km.
FIT_Z_KM = np.array([86.0, 91.0, 100.0, 110.0, 120.0, 150.0, 200.0, 300.0, 500.0, 750.0, 1000.0])
_FIT_LN_P_PUBLISHED = np.array([
    [0.0, 2.159582e-06, -4.836957e-04, -1.425192e-01, 1.347530e+01],
    [0.0, 3.304895e-05, -9.062730e-03, 6.516698e-01, -1.103037e+01],
    [0.0, 6.693926e-05, -1.945388e-02, 1.719080e+00, -4.775030e+01],
    [0.0, -6.539316e-05, 2.485568e-02, -3.223620e+00, 1.359355e+02],
    [2.283506e-07, -1.343221e-04, 2.999016e-02, -3.055446e+00, 1.135764e+02],
    [1.209434e-08, -9.692458e-06, 3.002041e-03, -4.523015e-01, 1.919151e+01],
    [8.113942e-10, -9.822568e-07, 4.687616e-04, -1.231710e-01, 3.067409e+00],
    [9.814674e-11, -1.654439e-07, 1.148115e-04, -5.431334e-02, -2.011365e+00],
    [-7.835161e-11, 1.964589e-07, -1.657213e-04, 4.305869e-02, -1.477132e+01],
    [2.813255e-11, -1.120689e-07, 1.695568e-04, -1.188941e-01, 1.456718e+01],
])
_FIT_LN_RHO_PUBLISHED = np.array([
    [0.0, -3.322622e-06, 9.111460e-04, -2.609971e-01, 5.944694e+00],
    [0.0, 2.873405e-05, -8.492037e-03, 6.541179e-01, -2.362010e+01],
    [-1.240774e-05, 5.162063e-03, -8.048342e-01, 5.555996e+01, -1.443338e+03],
    [0.0, -8.854164e-05, 3.373254e-02, -4.390837e+00, 1.765294e+02],
    [3.661771e-07, -2.154344e-04, 4.809214e-02, -4.884744e+00, 1.723597e+02],
    [1.906032e-08, -1.527799e-05, 4.724294e-03, -6.992340e-01, 2.050921e+01],
    [1.199282e-09, -1.451051e-06, 6.910474e-04, -1.736220e-01, -5.321644e+00],
    [1.140564e-10, -2.130756e-07, 1.570762e-04, -7.029296e-02, -1.289844e+01],
    [8.105631e-12, -2.358417e-09, -2.635110e-06, -1.562608e-02, -2.002246e+01],
    [-3.701195e-12, -8.608611e-09, 5.118829e-05, -6.600998e-02, -6.137674e+00],
])

_GMR = G0 * US76_M0 / US76_R_STAR  # K/m', hydrostatic constant g0 M0 / R*


def geopotential_height(z):      # compiled below, after the import-time constants
    """Geopotential height H = r0 z / (r0 + z), r0 = 6356766 m (NOAA-S/T 76-1562) [m']."""
    return US76_R0 * z / (US76_R0 + z)


@njit
def geometric_height(h_geopot):
    """Geometric height z = r0 H / (r0 − H), inverse of :func:`geopotential_height` [m]."""
    return US76_R0 * h_geopot / (US76_R0 - h_geopot)


def _layer_pressure(p_b, t_b, l_b, dh):      # compiled below, after the import-time constants
    """Hydrostatic pressure dh [m'] above a layer base of the standard's layers [Pa].

    L ≠ 0: P = P_b (T_b / (T_b + L dh))^(g0 M0 / (R* L)); L = 0: P = P_b exp(−g0 M0 dh / (R* T_b)).
    """
    if l_b == 0.0:
        return p_b * math.exp(-_GMR * dh / t_b)
    return p_b * (t_b / (t_b + l_b * dh)) ** (_GMR / l_b)


def _base_pressures():
    """P_b of each layer by continuity from P0 (NOAA-S/T 76-1562 layer equations)."""
    p_b = [US76_P0]
    for i in range(len(H_B) - 1):
        p_b.append(_layer_pressure(p_b[i], T_B[i], L_B[i], H_B[i + 1] - H_B[i]))
    return np.array(p_b)


P_B = _base_pressures()


def _layers(h_geopot):      # compiled below, after the import-time constants
    """(T_M, P) of the standard's layers at geopotential height H, last layer unbounded."""
    h = max(h_geopot, H_MIN)
    i = 0
    while i < H_B.shape[0] - 1 and h >= H_B[i + 1]:
        i += 1
    dh = h - H_B[i]
    return T_B[i] + L_B[i] * dh, _layer_pressure(P_B[i], T_B[i], L_B[i], dh)


def _pinned_fits(published, levels):
    """Band fits of ln P or ln ρ with a linear term added so that both ends of each band
    take the given level value: the layer value at 86 km (continuity with the layers),
    the standard's printed Table I values at 91, 100, 110, 120, 150, 200, 300, 500 and
    1000 km, and at 750 km (no printed level there) the mean of the two bands' fits.
    The published fits differ from the levels by at most 7e-4 in ln (and jump by as much
    across band edges); after pinning, adjacent bands meet to rounding.

    ``published`` is (10, 5) [A, B, C, D, E] in km; ``levels`` maps z [km] to the level
    value of ln P or ln ρ. Returns the pinned coefficients, same layout.
    """
    n = published.shape[0]
    ln_edge = np.empty(n + 1)
    for k, zk in enumerate(FIT_Z_KM):
        if zk in levels:
            ln_edge[k] = levels[zk]
        else:
            ln_edge[k] = 0.5 * (np.polyval(published[k - 1], zk) + np.polyval(published[k], zk))
    pinned = published.copy()
    for k in range(n):
        za, zb = FIT_Z_KM[k], FIT_Z_KM[k + 1]
        da = ln_edge[k] - np.polyval(published[k], za)
        db = ln_edge[k + 1] - np.polyval(published[k], zb)
        slope = (db - da) / (zb - za)
        pinned[k, 3] += slope
        pinned[k, 4] += da - slope * za
    return pinned


def _upper_fits():
    """(ln P, ln ρ) band fits pinned to the 86 km layer value and the Table I levels."""
    t_86, p_86 = _layers(geopotential_height(Z_UPPER))
    rho_86 = p_86 * US76_M0 / (US76_R_STAR * t_86)
    ln_p = {86.0: math.log(p_86)}
    ln_rho = {86.0: math.log(rho_86)}
    for z_km, p, rho in _UPPER_NODES:
        ln_p[z_km], ln_rho[z_km] = math.log(p), math.log(rho)
    return _pinned_fits(_FIT_LN_P_PUBLISHED, ln_p), _pinned_fits(_FIT_LN_RHO_PUBLISHED, ln_rho)


# (10, 5) coefficients actually used: ln P and ln rho quartics in z [km] per band
FIT_LN_P, FIT_LN_RHO = _upper_fits()

# The constants above come from the plain Python functions: calling a compiled one at import
# starts numba's compiler (0.3 s) in every process that imports this module, also in one that
# never flies (a Monte Carlo campaign's parent, through the vehicle schema).
geopotential_height = njit(geopotential_height)
_layer_pressure = njit(_layer_pressure)
_layers = njit(_layers)


@njit
def _quartic(c, k, x):
    """c[k, 0] x⁴ + c[k, 1] x³ + c[k, 2] x² + c[k, 3] x + c[k, 4] (Horner)."""
    return (((c[k, 0] * x + c[k, 1]) * x + c[k, 2]) * x + c[k, 3]) * x + c[k, 4]


@njit
def _upper_pressure_density(z):
    """(P [Pa], ρ [kg/m³]) of the 1976 upper atmosphere for 86 km <= z <= 1000 km.

    ln P and ln ρ are quartics in z [km] in ten bands with edges at 86, 91, 100, 110, 120,
    150, 200, 300, 500, 750 and 1000 km: R. A. Braeunig's published fits to the tables of
    the U.S. Standard Atmosphere, 1976 (NOAA-S/T 76-1562), with a linear term per band
    that pins both band ends to the standard's printed level values (:func:`_pinned_fits`),
    so P and ρ are continuous at 86 km and across band edges. Within 0.15 % of the
    standard's Table I (tests/reference/us76_1976_upper_midlayer.csv).
    """
    x = 1.0e-3 * z
    k = segment(x, FIT_Z_KM)
    return math.exp(_quartic(FIT_LN_P, k, x)), math.exp(_quartic(FIT_LN_RHO, k, x))


@njit
def _upper_temperature(z):
    """Kinetic temperature of the 1976 standard for 86 km <= z [K] (NOAA-S/T 76-1562).

    Isothermal 186.8673 K for 86 - 91 km; elliptical T = Tc + A √(1 − ((z − 91 km)/a)²),
    Tc = 263.1905 K, A = −76.3232 K, a = −19.9429 km for 91 - 110 km; linear 240 K +
    12 K/km (z − 110 km) for 110 - 120 km; above, T = T∞ − (T∞ − T10) exp(−λ ξ) with
    T∞ = 1000 K, T10 = 360 K, λ = 0.01875 /km and ξ = (z − 120 km)(r0 + 120 km)/(r0 + z).
    """
    if z < Z_8:
        return T_7
    if z < Z_9:
        u = (z - Z_8) / ELL_SEMI
        return ELL_TC + ELL_A * math.sqrt(1.0 - u * u)
    if z < Z_10:
        return T_9 + L_9 * (z - Z_9)
    xi = (z - Z_10) * (US76_R0 + Z_10) / (US76_R0 + z)
    return T_INF - (T_INF - T_10) * math.exp(-LAMBDA * xi)


@njit_entry
def atmosphere(z, model):
    """US76 state at geometric (geodetic) height z [m] for model code 0 or 1.

    Returns (temperature [K], pressure [Pa], density [kg/m³], sound_speed [m/s]): the
    standard's layers below 86 km (model 0: also above, isothermally continued); model 1
    above 86 km: :func:`_upper_temperature` and :func:`_upper_pressure_density`.
    P = ρ = 0 above 1000 km.
    """
    if model == MODEL_USSA1976 and z > Z_UPPER:
        t = _upper_temperature(z)
        p, rho = _upper_pressure_density(min(z, Z_TOP))
    else:
        t, p = _layers(geopotential_height(z))
        rho = p * US76_M0 / (US76_R_STAR * t)
    if z > Z_TOP:
        p, rho = 0.0, 0.0
    return t, p, rho, math.sqrt(US76_GAMMA * US76_R_STAR * t / US76_M0)
