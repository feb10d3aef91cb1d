"""A launcher's TVC loop linearised at one frozen-time slice, from the compiled flight code itself:
the loop transfer, its frequency response and stability margins, closed-loop stability and modes.

At a frozen-time slice of the nominal's powered flight (docs/model.md §8.9; the slices along the
ascent are :mod:`bellerophon.linear.slices`') the loop is linearised by central differences of the
very functions the flight runs, one autopilot tick at a time:

* the sampled plant x_{k+1} = Φ x_k + Γ u_k is the Jacobian of ``core.integrate.rk4_step`` over
  one tick with the nozzle command u held (the zero-order hold is exact: the flight holds it too),
  in the minimal coordinates ξ = (ε_y, ε_z, δq, δr, δ_nozzle): ε the small pitch and yaw rotation
  of the body from the nominal attitude (q = q₀ ⊗ [1, ε/2]), the pitch and yaw rates, the nozzle
  angles (their first-order actuator is part of the step). What the loop does not act on is
  frozen along the nominal (a frozen-time slice): the velocity (an attitude change is an
  angle-of-attack change, but the trajectory's own slow response to it is not part of the loop)
  and the roll angle and rate (the nozzle has no roll authority; left free, their slow coupling
  near 0.1-0.2 rad/s puts a near-cancelling pole-zero pair into the pitch and yaw loops);
* the controller u_k = K_ξ ξ_k + K_z z_k, z_{k+1} = z_k + Z_ξ ξ_k is the Jacobian of
  ``core.integrate.gnc_tick``, the sliding-mode law with its integral state z. Inside the
  boundary layer (|s| < Φ) the law is linear; a slice outside it is flagged.

The loop is broken at one nozzle command (pitch: δ_z, yaw: δ_y) with the other closed, giving
the discrete loop transfer L(z) = −K_i (zI − A)⁻¹ B_i; the gain margins (upper, and lower where
the airframe is aerodynamically unstable), the phase margin, their frequencies and the delay
margin PM/ω_c come from ``control.stability_margins`` on its frequency response (the Python
Control Systems Library), as do the Bode and Nichols data. Every closed-loop matrix (one channel
closed for a loop transfer, both for stability and the closed-loop modes) is
:func:`closed_loop_matrix`'s.
"""
import math
from dataclasses import dataclass

import numpy as np

from bellerophon.core.integrate import gnc_tick, rk4_step
from bellerophon.core.state import N_CMD, Q_B2I, TVC_Y, TVC_Z, U_INTEGRAL, U_TVC_Y, U_TVC_Z, W_BI_B
from bellerophon.core.vec import quat_conj, quat_mul, quat_normalize
from bellerophon.linear.modes import mode_parameters

N_XI = 6                    # ε_y, ε_z, δq, δr, δ_nozzle (2)
STEPS = np.array([1e-6] * 2 + [1e-6] * 2 + [1e-7] * 2)   # central-difference steps
U_STEP = 1e-7               # rad, nozzle command
Z_STEP = 1e-6               # s, integral state
AXES = {"pitch": (U_TVC_Z, U_TVC_Y), "yaw": (U_TVC_Y, U_TVC_Z)}   # (broken channel, closed one)


@dataclass(frozen=True)
class Slice:
    """One frozen-time linearisation: the sampled plant and the controller (SI, radians)."""
    t: float                # [s]
    stage: int
    tick: float             # autopilot period T [s]
    phi: np.ndarray         # (6, 6)
    gamma: np.ndarray       # (6, 2): columns δ_y, δ_z commands
    k_xi: np.ndarray        # (2, 6)
    k_z: np.ndarray         # (2, 3)
    z_xi: np.ndarray        # (3, 6): z_{k+1} − z_k per ξ
    in_boundary_layer: bool


def _apply(x0, xi):
    """The state x0 moved by the minimal coordinates ξ."""
    x = x0.copy()
    q = quat_mul(tuple(x0[Q_B2I:Q_B2I + 4]), (1.0, 0.0, 0.5 * xi[0], 0.5 * xi[1]))
    x[Q_B2I:Q_B2I + 4] = quat_normalize(q)
    x[W_BI_B + 1] += xi[2]
    x[W_BI_B + 2] += xi[3]
    x[TVC_Y] += xi[4]
    x[TVC_Z] += xi[5]
    return x


def _coordinates(x, ref):
    """ξ of state x relative to the state ref (the inverse of :func:`_apply` to first order)."""
    dq = quat_mul(quat_conj(tuple(ref[Q_B2I:Q_B2I + 4])), tuple(x[Q_B2I:Q_B2I + 4]))
    sign = 1.0 if dq[0] >= 0.0 else -1.0
    return np.r_[2.0 * sign * np.array(dq[2:]), x[W_BI_B + 1:W_BI_B + 3] - ref[W_BI_B + 1:W_BI_B + 3],
                 x[TVC_Y] - ref[TVC_Y], x[TVC_Z] - ref[TVC_Z]]


def _step(t, x, u, phase, stage, core):
    """x after one autopilot tick with u held (the flight's own RK4 steps)."""
    y = x.copy()
    n = phase.steps_per_tick
    h = phase.tick / n
    k = [np.empty(len(x)) for _ in range(5)]
    for j in range(n):
        rk4_step(t + j * h, y, h, u, phase, stage, core, *k)
    return y


def _controller(t, x, z, phase, stage, core):
    """(nozzle commands (δ_y, δ_z), next integral, surface-in-layer flag) of the autopilot at (t, x, z)."""
    u = np.zeros(N_CMD)
    u[U_INTEGRAL:U_INTEGRAL + 3] = z
    gnc_tick(t, x.copy(), u, phase.tick, phase, stage, core)
    return np.array([u[U_TVC_Y], u[U_TVC_Z]]), u[U_INTEGRAL:U_INTEGRAL + 3].copy()


def linearize(t, x0, z0, phase, stage, core, scale=1.0):
    """A :class:`Slice` at (t, x0) with the integral z0; ``scale`` multiplies every difference
    step (a second value checks the Jacobians)."""
    u0 = np.zeros(N_CMD)
    cmd0, _ = _controller(t, x0, z0, phase, stage, core)
    u0[U_TVC_Y], u0[U_TVC_Z] = cmd0
    x1 = _step(t, x0, u0, phase, stage, core)
    phi = np.empty((N_XI, N_XI))
    k_xi = np.empty((2, N_XI))
    z_xi = np.empty((3, N_XI))
    for i in range(N_XI):
        d = np.zeros(N_XI)
        d[i] = STEPS[i] * scale
        xp, xm = _apply(x0, d), _apply(x0, -d)
        phi[:, i] = (_coordinates(_step(t, xp, u0, phase, stage, core), x1)
                     - _coordinates(_step(t, xm, u0, phase, stage, core), x1)) / (2 * d[i])
        (cp, zp), (cm, zm) = _controller(t, xp, z0, phase, stage, core), _controller(t, xm, z0, phase, stage, core)
        k_xi[:, i] = (cp - cm) / (2 * d[i])
        z_xi[:, i] = (zp - zm) / (2 * d[i])
    gamma = np.empty((N_XI, 2))
    for c, slot in enumerate((U_TVC_Y, U_TVC_Z)):
        du = U_STEP * scale
        up, um = u0.copy(), u0.copy()
        up[slot] += du
        um[slot] -= du
        gamma[:, c] = (_coordinates(_step(t, x0, up, phase, stage, core), x1)
                       - _coordinates(_step(t, x0, um, phase, stage, core), x1)) / (2 * du)
    k_z = np.empty((2, 3))
    for i in range(3):
        dz = np.zeros(3)
        dz[i] = Z_STEP * scale
        k_z[:, i] = (_controller(t, x0, z0 + dz, phase, stage, core)[0]
                     - _controller(t, x0, z0 - dz, phase, stage, core)[0]) / (2 * dz[i])
    # the law is linear inside its boundary layer: a command that follows its Jacobian
    test = 0.05 * np.r_[np.full(2, 1e-3), np.full(2, 1e-3), np.zeros(2)]
    linear = np.allclose(_controller(t, _apply(x0, test), z0, phase, stage, core)[0] - cmd0, k_xi @ test,
                         rtol=1e-3, atol=1e-9)
    return Slice(t=t, stage=phase.stage, tick=phase.tick, phi=phi, gamma=gamma, k_xi=k_xi, k_z=k_z, z_xi=z_xi,
                 in_boundary_layer=bool(linear))


def closed_loop_matrix(sl, closed=(0, 1)):
    """The (9, 9) tick-to-tick matrix of slice ``sl``'s state (ξ, z) with the nozzle command
    channels ``closed`` (0: δ_y, 1: δ_z) fed back through the controller and the others open:
    ξ_{k+1} = (Φ + Γ_c K_ξc) ξ_k + Γ_c K_zc z_k, z_{k+1} = z_k + Z_ξ ξ_k."""
    c = list(closed)
    gamma = sl.gamma[:, c]
    a = np.zeros((N_XI + 3, N_XI + 3))
    a[:N_XI, :N_XI] = sl.phi + gamma @ sl.k_xi[c]
    a[:N_XI, N_XI:] = gamma @ sl.k_z[c]
    a[N_XI:, :N_XI] = sl.z_xi
    a[N_XI:, N_XI:] = np.eye(3)
    return a


def loop_transfer(sl, axis):
    """``control.StateSpace`` of the loop broken at ``axis``'s nozzle command (the other loop
    closed), in the negative-feedback form that ``control.stability_margins`` expects."""
    import control

    broken, closed = (0, 1) if AXES[axis][0] == U_TVC_Y else (1, 0)
    a = closed_loop_matrix(sl, (closed,))
    b = np.r_[sl.gamma[:, broken], np.zeros(3)].reshape(-1, 1)
    c = -np.r_[sl.k_xi[broken], sl.k_z[broken]].reshape(1, -1)
    return control.ss(a, b, c, np.zeros((1, 1)), dt=sl.tick)


FREQUENCIES = 600           # points of the frequency grid, log-spaced from 1e-3 rad/s to Nyquist
"""Enough: control's margin search interpolates between them (1e-6 relative on the closed form
of tests/linear/test_tvc_margins.py already at 300 points)."""


def frequency_response(sys, w):
    """L(e^{jωT}) of a discrete state-space loop at the frequencies ``w`` [rad/s]: one batched
    solve of (zI − A) x = B per frequency."""
    z = np.exp(1j * np.asarray(w) * sys.dt)
    a = np.asarray(sys.A, dtype=float)
    m = z[:, None, None] * np.eye(a.shape[0])[None] - a[None]
    x = np.linalg.solve(m, np.broadcast_to(np.asarray(sys.B, dtype=float), (len(z),) + sys.B.shape))
    return (np.asarray(sys.C, dtype=float)[None] @ x)[:, 0, 0] + float(np.asarray(sys.D)[0, 0])


@dataclass(frozen=True)
class Margins:
    """Stability margins of one loop (inf where the crossing does not exist)."""
    gain_margin_db: float           # upper: the gain may rise this much [dB]
    gain_margin_low_db: float       # lower (an unstable airframe): it may fall this much [dB], as a negative number; -inf: none
    phase_margin_deg: float         # smallest, over the gain crossings [deg]
    phase_crossover: float          # of the upper gain margin [rad/s]
    gain_crossover: float           # of the phase margin [rad/s]
    delay_margin: float             # smallest PM/ω_c over the gain crossings [s]


def margins(sys):
    """:class:`Margins` of a discrete loop transfer, from its frequency response on a dense grid
    up to the Nyquist frequency (``control.frd`` and ``control.stability_margins``; the grid
    keeps clear of ω = 0, where the rigid body's and the integral's poles at z = 1 sit).

    The phase margin at a gain crossing with phase φ is its distance to the nearest critical
    phase, 180° − |φ| with φ wrapped to (−180°, 180°]; the delay margin is the smallest time
    delay whose lag ωτ takes φ onto −180°, ((φ + 180°) mod 360°)/ω. Both readings hold for the
    conditionally stable loop of an aerodynamically unstable airframe, where the loop crosses
    0 dB more than once; closed-loop stability itself is :func:`closed_loop_stable`'s.
    """
    import control

    w = np.logspace(-3.0, math.log10(math.pi / sys.dt) - 1e-9, FREQUENCIES)
    gm, _, _, w_pc, w_gc, _ = control.stability_margins(control.frd(frequency_response(sys, w), w), returnall=True)
    gm_db = 20.0 * np.log10(np.asarray(gm, dtype=float)) if len(gm) else np.array([])
    upper = gm_db[gm_db > 0.0]
    lower = gm_db[gm_db < 0.0]
    w_pc, w_gc = np.asarray(w_pc, dtype=float), np.asarray(w_gc, dtype=float)
    if len(w_gc):
        phi = np.degrees(np.angle(frequency_response(sys, w_gc)))          # wrapped to (−180, 180]
        pm = 180.0 - np.abs(phi)
        delay = np.radians(np.mod(phi + 180.0, 360.0)) / w_gc
        i = int(np.argmin(pm))
        phase, crossover, delay_margin = float(pm[i]), float(w_gc[i]), float(delay.min())
    else:
        phase, crossover, delay_margin = math.inf, math.nan, math.inf
    return Margins(gain_margin_db=float(upper.min()) if len(upper) else math.inf,
                   gain_margin_low_db=float(lower.max()) if len(lower) else -math.inf,
                   phase_margin_deg=phase,
                   phase_crossover=float(w_pc[gm_db > 0.0][np.argmin(upper)]) if len(upper) else math.nan,
                   gain_crossover=crossover, delay_margin=delay_margin)


SLOW_GROWTH_S = 10.0
"""A closed-loop mode that grows more slowly than e-fold in this time [s] is not an attitude-loop
instability: the loop crosses over near 10 rad/s; the one neutral mode it does not act on (the
integral of a roll error) sits at |λ| = 1."""


def closed_loop_stable(sl):
    """Whether the sampled loop with both nozzle channels closed is stable: every eigenvalue
    inside the unit circle, but for the neutral mode the loop does not act on, at 1
    (|λ| < exp(T/:data:`SLOW_GROWTH_S`))."""
    a = closed_loop_matrix(sl)
    return bool(np.all(np.abs(np.linalg.eigvals(a)) < math.exp(sl.tick / SLOW_GROWTH_S)))


COORDINATES = ("eps_y", "eps_z", "q", "r", "nozzle_y", "nozzle_z", "integral_x", "integral_y", "integral_z")
"""Names of the closed-loop slice's coordinates: ξ (:func:`linearize`) and the autopilot integral."""
_GROUPS = (("pitch attitude loop", ("eps_y", "q")), ("yaw attitude loop", ("eps_z", "r")),
           ("nozzle actuator", ("nozzle_y", "nozzle_z")), ("autopilot integral", ("integral_y", "integral_z")),
           ("roll integral (no nozzle authority)", ("integral_x",)))


def slice_modes(sl):
    """The closed-loop modes of one slice (both nozzle channels closed): rows with the
    continuous-time eigenvalue λ = ln(z)/T of each discrete pole z (one row per pair, fastest
    first), its ωn, ζ, period and times (:func:`bellerophon.linear.modes.mode_parameters`), and a
    name from the coordinates that dominate its eigenvector, each as an angle (rates over ω_n)."""
    lam, vec = np.linalg.eig(closed_loop_matrix(sl))
    rows = []
    for k in np.argsort(-np.abs(lam)):
        if lam[k].imag < 0:
            continue
        s = complex(np.log(lam[k]) / sl.tick)
        wn = max(abs(s), 1e-9)
        w = np.abs(vec[:, k]) * np.r_[np.ones(2), np.full(2, 1.0 / wn), np.ones(5)]
        w = w / w.max()
        share = {name: float(w[[COORDINATES.index(c) for c in cols]].max()) for name, cols in _GROUPS}
        name = max(share, key=share.get)
        rows.append({"name": name, **mode_parameters(s),
                     "dominant_states": ", ".join(f"{c} {v:.2f}" for c, v in
                                                  sorted(zip(COORDINATES, w), key=lambda cv: -cv[1])[:3])})
    return rows
