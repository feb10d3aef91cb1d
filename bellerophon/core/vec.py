"""Small-vector and quaternion helpers on tuples (no heap allocation inside loops).

Quaternions are Hamilton, scalar first ``q = (q0, q1, q2, q3)``. For the attitude
quaternion ``q_b2i`` the active rotation ``v_eci = q ⊗ [0, v_b] ⊗ q*`` takes body
components to ECI components, and ``dcm_from_quat(q_b2i)`` is the passive DCM ``C_i2b``
(docs/model.md eq. 1.7), the same numbers as MathWorks' Aerospace Blockset convention.
"""
import math

from ._jit import njit, njit_entry


@njit_entry
def add3(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@njit_entry
def sub3(a, b):
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@njit_entry
def scale3(s, a):
    return (s * a[0], s * a[1], s * a[2])


@njit
def dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@njit_entry
def cross3(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@njit_entry
def norm3(a):
    return math.sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2])


@njit
def unit3(a):
    n = norm3(a)
    return (a[0] / n, a[1] / n, a[2] / n)


@njit_entry
def mat_vec(m, v):
    """m @ v for a 3x3 matrix given as a tuple of three row tuples."""
    return (dot3(m[0], v), dot3(m[1], v), dot3(m[2], v))


@njit_entry
def mat_t_vec(m, v):
    """m.T @ v for a 3x3 matrix given as a tuple of three row tuples."""
    return (m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
            m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
            m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2])


@njit
def transpose3(m):
    """m.T for a 3x3 matrix given as a tuple of three row tuples."""
    return ((m[0][0], m[1][0], m[2][0]), (m[0][1], m[1][1], m[2][1]), (m[0][2], m[1][2], m[2][2]))


@njit_entry
def mat_mul(a, b):
    """a @ b for 3x3 matrices given as tuples of row tuples."""
    bt = transpose3(b)
    return ((dot3(a[0], bt[0]), dot3(a[0], bt[1]), dot3(a[0], bt[2])),
            (dot3(a[1], bt[0]), dot3(a[1], bt[1]), dot3(a[1], bt[2])),
            (dot3(a[2], bt[0]), dot3(a[2], bt[1]), dot3(a[2], bt[2])))


@njit_entry
def quat_mul(a, b):
    """Hamilton product a ⊗ b = [a0 b0 − a·b, a0 b + b0 a + a × b]."""
    return (a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
            a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
            a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
            a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0])


@njit_entry
def quat_conj(q):
    return (q[0], -q[1], -q[2], -q[3])


@njit_entry
def quat_normalize(q):
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


@njit_entry
def quat_rotate(q, v):
    """Active rotation q ⊗ [0, v] ⊗ q*: body components -> ECI components for q_b2i."""
    t = quat_mul(quat_mul(q, (0.0, v[0], v[1], v[2])), quat_conj(q))
    return (t[1], t[2], t[3])


@njit
def quat_rate(q, w):
    """Attitude kinematics q̇ = ½ q ⊗ [0, w], w = body rate wrt inertial, body axes."""
    p, qq, r = w[0], w[1], w[2]
    return (-0.5 * (q[1] * p + q[2] * qq + q[3] * r),
            0.5 * (q[0] * p + q[2] * r - q[3] * qq),
            0.5 * (q[0] * qq + q[3] * p - q[1] * r),
            0.5 * (q[0] * r + q[1] * qq - q[2] * p))


@njit_entry
def dcm_from_quat(q):
    """C(q) of docs/model.md eq. 1.7; for q_b2i this is C_i2b (v_b = C v_eci)."""
    q0, q1, q2, q3 = q[0], q[1], q[2], q[3]
    return ((q0 * q0 + q1 * q1 - q2 * q2 - q3 * q3, 2.0 * (q1 * q2 + q0 * q3), 2.0 * (q1 * q3 - q0 * q2)),
            (2.0 * (q1 * q2 - q0 * q3), q0 * q0 - q1 * q1 + q2 * q2 - q3 * q3, 2.0 * (q2 * q3 + q0 * q1)),
            (2.0 * (q1 * q3 + q0 * q2), 2.0 * (q2 * q3 - q0 * q1), q0 * q0 - q1 * q1 - q2 * q2 + q3 * q3))


@njit_entry
def quat_from_dcm(c):
    """Inverse of :func:`dcm_from_quat` by Shepperd's largest-pivot method; returns q0 >= 0."""
    tr = c[0][0] + c[1][1] + c[2][2]
    if tr >= c[0][0] and tr >= c[1][1] and tr >= c[2][2]:
        q0 = 0.5 * math.sqrt(1.0 + tr)
        f = 0.25 / q0
        q = (q0, (c[1][2] - c[2][1]) * f, (c[2][0] - c[0][2]) * f, (c[0][1] - c[1][0]) * f)
    elif c[0][0] >= c[1][1] and c[0][0] >= c[2][2]:
        q1 = 0.5 * math.sqrt(1.0 + 2.0 * c[0][0] - tr)
        f = 0.25 / q1
        q = ((c[1][2] - c[2][1]) * f, q1, (c[0][1] + c[1][0]) * f, (c[0][2] + c[2][0]) * f)
    elif c[1][1] >= c[2][2]:
        q2 = 0.5 * math.sqrt(1.0 + 2.0 * c[1][1] - tr)
        f = 0.25 / q2
        q = ((c[2][0] - c[0][2]) * f, (c[0][1] + c[1][0]) * f, q2, (c[1][2] + c[2][1]) * f)
    else:
        q3 = 0.5 * math.sqrt(1.0 + 2.0 * c[2][2] - tr)
        f = 0.25 / q3
        q = ((c[0][1] - c[1][0]) * f, (c[0][2] + c[2][0]) * f, (c[1][2] + c[2][1]) * f, q3)
    q = quat_normalize(q)
    if q[0] < 0.0:
        q = (-q[0], -q[1], -q[2], -q[3])
    return q


@njit
def rot3(a):
    """Passive elementary rotation about z (docs/model.md §0)."""
    c, s = math.cos(a), math.sin(a)
    return ((c, s, 0.0), (-s, c, 0.0), (0.0, 0.0, 1.0))


@njit_entry
def dcm_from_euler321(roll, pitch, yaw):
    """C = R1(roll) R2(pitch) R3(yaw): the 3-2-1 sequence, closed form of docs/model.md §1.6."""
    cf, sf = math.cos(roll), math.sin(roll)
    ct, st = math.cos(pitch), math.sin(pitch)
    cp, sp = math.cos(yaw), math.sin(yaw)
    return ((ct * cp, ct * sp, -st),
            (sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct),
            (cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct))


@njit
def euler321_from_dcm(c):
    """(roll, pitch, yaw) from C = R1 R2 R3 (docs/model.md §1.6); at gimbal lock roll = 0 (output only).

    Pitch is atan2(−C13, √(C11² + C12²)), equal to −asin(C13) but well conditioned at ±90°,
    where a balloon-launched vehicle starts.
    """
    pitch = math.atan2(-c[0][2], math.sqrt(c[0][0] * c[0][0] + c[0][1] * c[0][1]))
    if abs(c[0][2]) > 1.0 - 1e-10:
        return 0.0, pitch, math.atan2(-c[1][0], c[1][1])
    return math.atan2(c[1][2], c[2][2]), pitch, math.atan2(c[0][1], c[0][0])


@njit
def segment(x, xp):
    """Index lo of the table segment xp[lo] <= x < xp[lo + 1] (binary search; x inside the table)."""
    lo, hi = 0, len(xp) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid
        else:
            hi = mid
    return lo
