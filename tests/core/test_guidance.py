"""Steering law (core/guidance.py) against docs/model.md §8.4 and §10.1, from a hand-built Guidance.

Only the model's own inputs are built here: a :class:`~bellerophon.params.types.Guidance` whose
3-row steering table (t, pitch, azimuth) sits in a pool after an unrelated table, and the
vehicle's position given directly (geodetic point, Greenwich angle, NED frame).

Independent references written in this file: the WGS84 geodetic -> ECEF formula and the NED
basis (rows N, E, D in ECEF) of docs/model.md §2.2/§2.4, R3(θ) for ECI -> ECEF (§2.5), scipy's
Rotation for the quaternion, and a central difference of the commanded attitude for the
commanded rate. The commanded frame D has body x at pitch θ_c above the local horizontal and
heading ψ_c, and no roll (its y axis horizontal); its rate wrt ECI is the table's pitch and
heading rates plus the rotation of the local NED frame (Earth rate and transport rate).
"""
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from bellerophon.constants import OMEGA_EARTH
from bellerophon.core.earth import ecef_to_geodetic
from bellerophon.core.guidance import HEADING_LAUNCH_PLANE, HEADING_LOCAL, steering_command
from bellerophon.core.table import Table
from bellerophon.params.types import Guidance

A = 6378137.0                       # WGS84 semi-major axis [m]
F = 1.0 / 298.257223563             # WGS84 flattening
E2 = F * (2.0 - F)
T_ROWS = np.array([0.0, 10.0, 30.0])
PITCH_DEG = np.array([90.0, 70.0, 30.0])
AZIMUTH_DEG = np.array([90.0, 100.0, 130.0])


def _guidance(azimuth_deg=AZIMUTH_DEG, heading=HEADING_LOCAL, normal=(0.0, 0.0, 1.0)):
    dummy = np.array([-1.0, 1.0, 5.0, 6.0])               # a 2-row, 2-column table before ours
    data = np.concatenate([dummy, T_ROWS, np.radians(PITCH_DEG), np.radians(azimuth_deg)])
    return Guidance(steering_table=Table(4, 3), heading_reference=heading,
                    plane_normal_eci=tuple(float(v) for v in normal)), data


def _ecef(lat, lon, h):
    n = A / math.sqrt(1.0 - E2 * math.sin(lat) ** 2)
    return np.array([(n + h) * math.cos(lat) * math.cos(lon), (n + h) * math.cos(lat) * math.sin(lon),
                     (n * (1.0 - E2) + h) * math.sin(lat)])


def _c_e2n(lat, lon):
    sl, cl, so, co = math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)
    return np.array([[-sl * co, -sl * so, cl], [-so, co, 0.0], [-cl * co, -cl * so, -sl]])


def _c_i2e(theta):
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def _tup(m):
    return tuple(tuple(float(v) for v in row) for row in m)


def _command(t, lat, lon, h, theta, guidance, data, v_ecef_n=(0.0, 0.0, 0.0), tick=0.0):
    """steering_command at a geodetic point, held over ``tick`` seconds (0: the instantaneous
    rate); returns (q_d2i, w_di_d, pitch, yaw) and C_i2n."""
    c_e2n = _c_e2n(lat, lon)
    r_eci = _c_i2e(theta).T @ _ecef(lat, lon, h)
    out = steering_command(float(t), float(tick), tuple(float(v) for v in r_eci), tuple(float(v) for v in v_ecef_n),
                           lat, h, _tup(c_e2n), theta, guidance, data)
    return out, c_e2n @ _c_i2e(theta), r_eci


def _axes_ned(q_d2i, c_i2n):
    """Columns: the commanded frame's x, y, z axes in NED components."""
    c_d2i = Rotation.from_quat([q_d2i[1], q_d2i[2], q_d2i[3], q_d2i[0]]).as_matrix()
    return c_i2n @ c_d2i


LAT, LON, H, THETA = math.radians(28.5), math.radians(-80.6), 30e3, 0.7


@pytest.mark.parametrize("t", [4.0, 10.0, 25.0, 50.0])
def test_local_heading_pitch_and_heading_from_the_table(t):
    """HEADING_LOCAL: pitch_cmd and yaw_cmd are the table interpolated at t (between rows, at a
    row, clamped after the last one), and the commanded x axis in NED points at that pitch above
    the horizon (asin(−x_D)) and that heading (atan2(x_E, x_N)); its y axis is horizontal (no
    roll) and the frame is right-handed. Tolerance 1e-12 rad (trigonometry of unit vectors;
    asin at 82° amplifies rounding 7 times)."""
    guidance, data = _guidance()
    (q_d2i, _, pitch, yaw), c_i2n, _ = _command(t, LAT, LON, H, THETA, guidance, data)
    assert pitch == pytest.approx(math.radians(np.interp(t, T_ROWS, PITCH_DEG)), rel=1e-15)
    assert yaw == pytest.approx(math.radians(np.interp(t, T_ROWS, AZIMUTH_DEG)), rel=1e-15)
    axes = _axes_ned(q_d2i, c_i2n)
    x, y = axes[:, 0], axes[:, 1]
    assert math.asin(-x[2]) == pytest.approx(pitch, abs=1e-12)
    assert math.atan2(x[1], x[0]) == pytest.approx(yaw, abs=1e-12)
    assert abs(y[2]) < 1e-14
    np.testing.assert_allclose(np.cross(x, y), axes[:, 2], atol=1e-14)


def _plane_through(lat, lon, theta, heading):
    """Unit normal (ECI) of the plane through the Earth's centre and the point, containing the
    horizontal direction at ``heading``: n = r̂ × d."""
    r = _c_i2e(theta).T @ _ecef(lat, lon, 0.0)
    d = (_c_e2n(lat, lon) @ _c_i2e(theta)).T @ np.array([math.cos(heading), math.sin(heading), 0.0])
    n = np.cross(r / np.linalg.norm(r), d)
    return n / np.linalg.norm(n)


@pytest.mark.parametrize("t", [4.0, 25.0])
def test_launch_plane_keeps_body_x_in_the_plane(t):
    """HEADING_LAUNCH_PLANE on the equator (geodetic and geocentric vertical coincide, so the
    local vertical lies in the plane): the commanded x axis lies in the plane (|x · n| < 1e-12),
    points downrange (x · (n × r̂) > 0) at the table's pitch, and the heading is that of the
    plane (60° here), whatever the table's azimuth column says."""
    lat, lon, theta = 0.0, math.radians(35.0), 0.4
    normal = _plane_through(lat, lon, theta, math.radians(60.0))
    guidance, data = _guidance(heading=HEADING_LAUNCH_PLANE, normal=normal)
    (q_d2i, _, pitch, yaw), c_i2n, r_eci = _command(t, lat, lon, H, theta, guidance, data)
    assert yaw == pytest.approx(math.radians(60.0), abs=1e-12)
    x_eci = c_i2n.T @ _axes_ned(q_d2i, c_i2n)[:, 0]
    assert abs(x_eci @ normal) < 1e-12
    assert x_eci @ np.cross(normal, r_eci) > 0.0
    assert math.asin(-(c_i2n @ x_eci)[2]) == pytest.approx(math.radians(np.interp(t, T_ROWS, PITCH_DEG)), abs=1e-12)


def test_launch_plane_heading_off_the_equator():
    """Downrange of the launch at 28.5° N (plane heading 90° there), 8° of longitude further:
    the heading is that of d = n × r̂ (geocentric r̂) in the local NED frame, 1e-12 rad; body x
    leaves the plane only by the angle between the geodetic vertical and the plane
    (|x · n| ≤ 1.01 |û · n|, ≈ 1e-3 rad here), far less than any wrong heading would."""
    normal = _plane_through(LAT, LON, THETA, math.radians(90.0))
    guidance, data = _guidance(heading=HEADING_LAUNCH_PLANE, normal=normal)
    # a point of the plane: rotate the launch point's geocentric direction about the normal
    r0 = _c_i2e(THETA).T @ _ecef(LAT, LON, 0.0)
    rotv = Rotation.from_rotvec(math.radians(8.0) * normal).apply(r0)
    lat, lon, _ = ecef_to_geodetic(tuple(float(v) for v in _c_i2e(THETA) @ rotv))
    (q_d2i, _, pitch, yaw), c_i2n, r_eci = _command(25.0, lat, lon, H, THETA, guidance, data)
    d_ned = c_i2n @ np.cross(normal, r_eci / np.linalg.norm(r_eci))
    assert yaw == pytest.approx(math.atan2(d_ned[1], d_ned[0]), abs=1e-12)
    assert abs(math.degrees(yaw) - 90.0) > 1.0          # the local heading has turned: not trivial
    x_eci = c_i2n.T @ _axes_ned(q_d2i, c_i2n)[:, 0]
    up_eci = c_i2n.T @ np.array([0.0, 0.0, -1.0])
    assert abs(x_eci @ normal) <= 1.01 * abs(up_eci @ normal) and abs(up_eci @ normal) > 1e-4


def _rate_by_difference(q_at, t, dt=1e-3):
    """w_d (commanded frame wrt ECI, its own axes) = 2 vec(q* ⊗ q̇), q̇ by a central difference."""
    q0, qp, qm = (np.array(q_at(s)) for s in (t, t + dt, t - dt))
    qp, qm = (q if q @ q0 > 0 else -q for q in (qp, qm))
    qdot = (qp - qm) / (2.0 * dt)
    a, b = np.array([q0[0], -q0[1], -q0[2], -q0[3]]), qdot
    vec = a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:])
    return 2.0 * vec


CONSTANT_AZIMUTH = np.array([75.0, 75.0, 75.0])


def test_commanded_rate_at_rest_on_the_earth():
    """A vehicle at rest on the rotating Earth (v_ecef = 0, θ = θ_0 + ω_e t), HEADING_LOCAL with a
    constant azimuth: w_di_d equals the rate of the commanded frame obtained by differencing
    q_d2i over ±1 ms, to 1e-10 rad/s (the commanded pitch is linear in t on the segment, the
    Earth rate constant: only rounding, ≈ eps/1 ms, remains). Its y component is the table's
    slope −2°/s plus at most the Earth rate."""
    guidance, data = _guidance(azimuth_deg=CONSTANT_AZIMUTH)
    t = 4.0

    def q_at(s):
        return _command(s, LAT, LON, H, THETA + OMEGA_EARTH * s, guidance, data)[0][0]
    w = np.array(_command(t, LAT, LON, H, THETA + OMEGA_EARTH * t, guidance, data)[0][1])
    np.testing.assert_allclose(w, _rate_by_difference(q_at, t), rtol=0.0, atol=1e-10)
    assert abs(w[1] - math.radians(-2.0)) <= OMEGA_EARTH
    assert np.linalg.norm(w - (0.0, math.radians(-2.0), 0.0)) == pytest.approx(OMEGA_EARTH, rel=1e-9)


def test_commanded_rate_includes_the_transport_rate():
    """A vehicle moving over the Earth (constant ECEF velocity, 900 m/s east, 120 m/s north,
    300 m/s up): the local NED frame turns with the transport rate, and w_di_d must equal the
    differenced rate of q_d2i along the straight ECEF path (geodetic position at each time from
    core.earth.ecef_to_geodetic, verified in test_earth.py), to 1e-9 rad/s; the transport rate
    (≈ 1.5e-4 rad/s) and a radius-of-curvature error in it (≈ 1e-6 rad/s) are both larger."""
    guidance, data = _guidance(azimuth_deg=CONSTANT_AZIMUTH)
    t = 25.0
    v_ned0 = np.array([120.0, 900.0, -300.0])
    v_ecef = _c_e2n(LAT, LON).T @ v_ned0
    r0 = _ecef(LAT, LON, H) - v_ecef * t             # so that the vehicle is at (LAT, LON, H) at t

    def at(s):
        lat, lon, h = ecef_to_geodetic(tuple(float(v) for v in r0 + v_ecef * s))
        return _command(s, lat, lon, h, THETA + OMEGA_EARTH * s, guidance, data, v_ecef_n=_c_e2n(lat, lon) @ v_ecef)
    w = np.array(at(t)[0][1])
    np.testing.assert_allclose(w, _rate_by_difference(lambda s: at(s)[0][0], t), rtol=0.0, atol=1e-9)
    still = np.array(_command(t, LAT, LON, H, THETA + OMEGA_EARTH * t, guidance, data)[0][1])
    assert np.linalg.norm(w - still) > 1e-4


def _moving(guidance, data, t, v_ned0=(120.0, 900.0, -300.0), lat0=LAT, lon0=LON, tick=0.0):
    """(w_di_d at t, the differenced rate of q_d2i) for a vehicle on a straight ECEF path through
    (lat0, lon0, H) at t with NED velocity ``v_ned0`` there."""
    v_ecef = _c_e2n(lat0, lon0).T @ np.array(v_ned0)
    r0 = _ecef(lat0, lon0, H) - v_ecef * t

    def at(s, held=0.0):
        lat, lon, h = ecef_to_geodetic(tuple(float(v) for v in r0 + v_ecef * s))
        return _command(s, lat, lon, h, THETA + OMEGA_EARTH * s, guidance, data,
                        v_ecef_n=_c_e2n(lat, lon) @ v_ecef, tick=held)
    return np.array(at(t, tick)[0][1]), _rate_by_difference(lambda s: at(s)[0][0], t)


def test_commanded_rate_includes_the_heading_rate_of_the_table():
    """HEADING_LOCAL with the table's turning azimuth (1°/s on the first segment): w_di_d equals
    the differenced rate of q_d2i to 1e-9 rad/s, so the heading rate ψ̇ (1.7e-2 rad/s) is in it,
    as ω_DN = (−ψ̇ sinθ, θ̇, ψ̇ cosθ) says (docs/model.md §8.4)."""
    guidance, data = _guidance()
    w, differenced = _moving(guidance, data, 4.0)
    np.testing.assert_allclose(w, differenced, rtol=0.0, atol=1e-9)


def test_commanded_rate_in_the_launch_plane_includes_the_heading_rate():
    """HEADING_LAUNCH_PLANE, a vehicle flying east at 28.5° N and 7 km/s (the upper stages): the
    local heading of the inertially fixed plane turns as the vehicle moves (ψ̇ ≈ 5e-4 rad/s); w_di_d
    equals the differenced rate of q_d2i to 1e-9 rad/s."""
    normal = _plane_through(LAT, LON, THETA, math.radians(90.0))
    guidance, data = _guidance(heading=HEADING_LAUNCH_PLANE, normal=normal)
    w, differenced = _moving(guidance, data, 25.0, v_ned0=(0.0, 7000.0, -100.0))
    np.testing.assert_allclose(w, differenced, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("start", [10.0 - 1e-9, 10.0, 10.0 + 1e-9])
def test_a_tick_that_starts_at_a_knot_turns_at_the_rate_it_flies(start):
    """The command is held over the tick [t, t + h]: its heading rate is the table's mean rate over
    the tick. A 0.1 s tick that starts on the azimuth knot at t = 10 s, or a rounding error before
    or after it (as a phase that starts there does), turns at the next segment's 1.5°/s, not the
    previous segment's 1°/s (which the instantaneous slope at 10 − 1e-9 s gives): the held rate
    equals the instantaneous one at exactly 10 s (the next segment's) to 1e-9 rad/s."""
    guidance, data = _guidance()
    on_knot = np.array(_command(10.0, LAT, LON, H, THETA, guidance, data)[0][1])
    held = np.array(_command(start, LAT, LON, H, THETA, guidance, data, tick=0.1)[0][1])
    np.testing.assert_allclose(held, on_knot, rtol=0.0, atol=1e-9)
    before = np.array(_command(10.0 - 1e-9, LAT, LON, H, THETA, guidance, data)[0][1])
    assert np.linalg.norm(before - on_knot) > math.radians(0.4)          # the knife edge the tick avoids
