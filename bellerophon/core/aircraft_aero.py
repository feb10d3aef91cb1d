"""Aircraft aerodynamics: body-axis force and moment about the CG from the air-relative state.

Two models, selected per vehicle (docs/model.md §16.2):

``AERO_DERIVATIVES`` — a stability-derivative set (the 747 of Nelson's appendix B, Roskam's
Beech 99). In stability axes, with α̂ = α − α_ref, q̂ = q c̄/2V, α̇̂ = α̇ c̄/2V, p̂ = p_s b/2V,
r̂ = r_s b/2V and the stability-axis rates p_s = p cos α + r sin α, r_s = −p sin α + r cos α:

    C_L = C_L0 + C_Lα α̂ + C_Lα̇ α̇̂ + C_Lq q̂ + C_Lδe δe        C_D = C_D0 + C_Dα α̂ + C_Dδe δe
    C_m = C_m0 + C_mα α̂ + C_mα̇ α̇̂ + C_mq q̂ + C_mδe δe
    C_Y = C_Yβ β + C_Yp p̂ + C_Yr r̂ + C_Yδa δa + C_Yδr δr      (C_l, C_n alike, on b)

forces q̄S(C_D, C_Y, C_L), rolling/yawing moments q̄Sb(C_l, C_n), pitching moment q̄Sc̄ C_m,
rotated to body axes by α: X = −D cos α + L sin α, Z = −D sin α − L cos α,
L_b = L_s cos α − N_s sin α, N_b = L_s sin α + N_s cos α (Nelson ch. 3; Etkin & Reid ch. 4).
α̇ is not a state: the caller passes the α̇ of the kinematics (ẇ u − u̇ w)/(u² + w²) from the
previous evaluation (zero at the start); C_Lα̇ and C_mα̇ are small terms.

``AERO_RCAM`` — the GARTEUR RCAM build-up (Lambrechts et al., GARTEUR TP-088-3, 1997), with the
constants of that definition: wing-body lift 5.5(α − α_L0) below α_switch = 14.5° and a cubic
above it, tail lift 3.1 (S_t/S) α_t with downwash ε = 0.25(α − α_L0) and α_t = α − ε + δ_T +
1.3 q l_t/V, drag 0.13 + 0.07(5.5α + 0.654)², side force −1.6β + 0.24δ_R; moment coefficients
about the aerodynamic centre on c̄ with rates scaled by c̄/V; moved to the CG by
F × (0.11 c̄, 0, 0.10 c̄) as tabulated. The RCAM's write-ups carry typos (drag sign, the C_n
constant, the cubic's a0); the values here are the ones that make the model continuous and
reproduce its published trim (tests/reference/rcam.py is an independent implementation).

Controls δ = (elevator or stabiliser, aileron, rudder) [rad]. Returns (force_b, moment_b) [N, N m].
"""
import math

from ._jit import njit, njit_entry
from .model_ids import AERO_MODELS, AERO_RCAM

MODELS = AERO_MODELS

# Order of AircraftAero.coeffs for AERO_DERIVATIVES (file keys in vehicle/aircraft_schema.py DERIVATIVE_KEYS)
(D_CL0, D_CLA, D_CLAD, D_CLQ, D_CLDE, D_CD0, D_CDA, D_CDDE, D_CM0, D_CMA, D_CMAD, D_CMQ, D_CMDE,
 D_CYB, D_CYP, D_CYR, D_CYDA, D_CYDR, D_CLLB, D_CLLP, D_CLLR, D_CLLDA, D_CLLDR,
 D_CNB, D_CNP, D_CNR, D_CNDA, D_CNDR) = range(28)
N_COEFFS = 28

# RCAM constants (GARTEUR TP-088-3)
RCAM_TAIL_AREA = 64.0          # S_t [m²]
RCAM_TAIL_ARM = 24.8           # l_t [m]
RCAM_ALPHA_L0 = -11.5 * math.pi / 180.0
RCAM_LIFT_SLOPE = 5.5          # n [1/rad]
RCAM_CUBIC = (-768.5, 609.2, -155.2, 15.212)   # a3, a2, a1, a0 (15.212: continuous at α_switch)
RCAM_ALPHA_SWITCH = 14.5 * math.pi / 180.0
RCAM_DOWNWASH = 0.25           # dε/dα
RCAM_AC_TO_CG = (0.11, 0.0, 0.10)   # × c̄ [m], as tabulated (see the module docstring)


@njit
def air_angles(v_air_b):
    """(V, α = atan2(w, u), β = asin(v/V)) of the air-relative body velocity (β = 0 at V = 0)."""
    u, v, w = v_air_b
    speed = math.sqrt(u * u + v * v + w * w)
    beta = math.asin(max(-1.0, min(1.0, v / speed))) if speed > 0.0 else 0.0
    return speed, math.atan2(w, u), beta


@njit
def stability_to_body(alpha, drag, side, lift, roll_s, pitch_s, yaw_s):
    """Forces (D, Y, L) and moments in stability axes -> body-axis force and moment."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    force_b = (-drag * ca + lift * sa, side, -drag * sa - lift * ca)
    moment_b = (roll_s * ca - yaw_s * sa, pitch_s, roll_s * sa + yaw_s * ca)
    return force_b, moment_b


@njit
def derivative_model(v_air_b, w_b, alpha_dot, density, delta, aero):
    """Stability-derivative forces and moments (module docstring, ``AERO_DERIVATIVES``)."""
    c = aero.coeffs
    speed, alpha, beta = air_angles(v_air_b)
    if speed < 1e-6:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    qbar_s = 0.5 * density * speed * speed * aero.ref_area
    ca, sa = math.cos(alpha), math.sin(alpha)
    p_s = w_b[0] * ca + w_b[2] * sa
    r_s = -w_b[0] * sa + w_b[2] * ca
    k_lon = aero.chord / (2.0 * speed)
    k_lat = aero.span / (2.0 * speed)
    a_hat = alpha - aero.alpha_ref
    ad_hat, q_hat, p_hat, r_hat = alpha_dot * k_lon, w_b[1] * k_lon, p_s * k_lat, r_s * k_lat
    de, da, dr = delta
    cl = c[D_CL0] + c[D_CLA] * a_hat + c[D_CLAD] * ad_hat + c[D_CLQ] * q_hat + c[D_CLDE] * de
    cd = c[D_CD0] + c[D_CDA] * a_hat + c[D_CDDE] * de
    cm = c[D_CM0] + c[D_CMA] * a_hat + c[D_CMAD] * ad_hat + c[D_CMQ] * q_hat + c[D_CMDE] * de
    cy = c[D_CYB] * beta + c[D_CYP] * p_hat + c[D_CYR] * r_hat + c[D_CYDA] * da + c[D_CYDR] * dr
    cll = c[D_CLLB] * beta + c[D_CLLP] * p_hat + c[D_CLLR] * r_hat + c[D_CLLDA] * da + c[D_CLLDR] * dr
    cn = c[D_CNB] * beta + c[D_CNP] * p_hat + c[D_CNR] * r_hat + c[D_CNDA] * da + c[D_CNDR] * dr
    return stability_to_body(alpha, qbar_s * cd, qbar_s * cy, qbar_s * cl, qbar_s * aero.span * cll,
                             qbar_s * aero.chord * cm, qbar_s * aero.span * cn)


@njit
def rcam_model(v_air_b, w_b, density, delta, aero):
    """RCAM forces and moments about the CG (module docstring, ``AERO_RCAM``)."""
    speed, alpha, beta = air_angles(v_air_b)
    if speed < 1e-6:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    s, cbar = aero.ref_area, aero.chord
    p, q, r = w_b
    d_t, d_a, d_r = delta
    if alpha <= RCAM_ALPHA_SWITCH:
        cl_wb = RCAM_LIFT_SLOPE * (alpha - RCAM_ALPHA_L0)
    else:
        a3, a2, a1, a0 = RCAM_CUBIC
        cl_wb = ((a3 * alpha + a2) * alpha + a1) * alpha + a0
    eps = RCAM_DOWNWASH * (alpha - RCAM_ALPHA_L0)
    alpha_t = alpha - eps + d_t + 1.3 * q * RCAM_TAIL_ARM / speed
    cl = cl_wb + 3.1 * (RCAM_TAIL_AREA / s) * alpha_t
    cd = 0.13 + 0.07 * (5.5 * alpha + 0.654) ** 2
    cy = -1.6 * beta + 0.24 * d_r
    qbar_s = 0.5 * density * speed * speed * s
    force_b = stability_to_body(alpha, qbar_s * cd, qbar_s * cy, qbar_s * cl, 0.0, 0.0, 0.0)[0]
    k_tail = RCAM_TAIL_AREA * RCAM_TAIL_ARM / (s * cbar)
    k_rate = cbar / speed
    c_roll = -1.4 * beta + k_rate * (-11.0 * p + 5.0 * r) - 0.6 * d_a + 0.22 * d_r
    c_pitch = (-0.59 - 3.1 * k_tail * (alpha - eps) - 4.03 * k_tail * (RCAM_TAIL_ARM / cbar) * k_rate * q
               - 3.1 * k_tail * d_t)
    c_yaw = (1.0 - alpha * 180.0 / (15.0 * math.pi)) * beta + k_rate * (1.7 * p - 11.5 * r) - 0.63 * d_r
    m_ac = (qbar_s * cbar * c_roll, qbar_s * cbar * c_pitch, qbar_s * cbar * c_yaw)
    lever = (RCAM_AC_TO_CG[0] * cbar, RCAM_AC_TO_CG[1] * cbar, RCAM_AC_TO_CG[2] * cbar)
    fx, fy, fz = force_b
    transfer = (fy * lever[2] - fz * lever[1], fz * lever[0] - fx * lever[2], fx * lever[1] - fy * lever[0])
    return force_b, (m_ac[0] + transfer[0], m_ac[1] + transfer[1], m_ac[2] + transfer[2])


@njit_entry
def aircraft_aero_b(v_air_b, w_b, alpha_dot, density, delta, aero):
    """Force and moment about the CG, body axes, of the vehicle's aerodynamic model."""
    if aero.model == AERO_RCAM:
        return rcam_model(v_air_b, w_b, density, delta, aero)
    return derivative_model(v_air_b, w_b, alpha_dot, density, delta, aero)
