"""The modes of an aircraft's linearisation: eigenvalues of A, named from their eigenvectors.

The servo block of A is triangular (the aircraft does not drive its servos), so the servo poles are
its diagonal and the rigid-body modes are the eigenvalues of the 10×10 rigid-body block. Each is
named from its eigenvector, normalised by :func:`mode_scales` (ΔV/V0, angles in rad, rates in rad/s,
h/(V0²/g)): longitudinal or lateral by where its weight lies; short period (α, q dominate) or
phugoid (V, θ dominate) for a longitudinal oscillatory pair; Dutch roll for the lateral oscillatory
pair; roll (fast) and spiral (slow) for the real lateral roots; heading and altitude for the roots
at (or next to) zero with ψ or h dominant. :func:`mode_parameters` gives ωn, ζ, period and the
times of any eigenvalue (the launcher's closed-loop modes use it too).
"""
import math
from dataclasses import dataclass

import numpy as np

from bellerophon.linear.aircraft import LATERAL, LONGITUDINAL, RIGID_STATES, SERVO_STATES

ZERO_EIGENVALUE = 1e-6          # |λ| below this [1/s] is an integrator (a zero root)


def mode_scales(states, v0, g):
    """Per-state scale for reading eigenvectors: ΔV/V0, h/(V0²/g), angles [rad], rates [rad/s]."""
    return np.array([v0 if s == "V" else v0 * v0 / g if s == "h" else 1.0 for s in states])


def mode_parameters(eigenvalue):
    """ωn, ζ, ωd, period, time to half / double amplitude and time constant of one eigenvalue λ = σ + iω.

    ωn = |λ|, ζ = −σ/ωn (±1 for a real root, NaN at zero), ωd = |ω|, period 2π/ωd (NaN unless
    oscillatory), t_half = ln 2/(−σ) (σ < 0), t_double = ln 2/σ (σ > 0), time constant −1/σ
    (real roots only). SI units, keys with their unit suffix.
    """
    lam = complex(eigenvalue)
    sigma, omega = lam.real, abs(lam.imag)
    wn = abs(lam)
    nan = math.nan
    return {"eigenvalue_real_per_s": sigma, "eigenvalue_imag_rad_per_s": omega,
            "omega_n_rad_per_s": wn, "omega_d_rad_per_s": omega,
            "zeta_ratio": -sigma / wn if wn > 0 else nan,
            "period_s": 2 * math.pi / omega if omega > 0 else nan,
            "t_half_s": math.log(2) / -sigma if sigma < 0 else nan,
            "t_double_s": math.log(2) / sigma if sigma > 0 else nan,
            "time_constant_s": -1.0 / sigma if omega == 0 and sigma != 0 else nan}


@dataclass
class Mode:
    name: str
    axis: str               # longitudinal | lateral | actuator
    eigenvalue: complex     # the one with imag >= 0 of a pair
    shape: dict             # state -> |component| normalised by the mode scales, max 1
    phase_deg: dict         # state -> phase of the component relative to the largest [deg]

    @property
    def oscillatory(self):
        return self.eigenvalue.imag > 0

    @property
    def integrator(self):
        return abs(self.eigenvalue) < ZERO_EIGENVALUE

    def parameters(self):
        """:func:`mode_parameters`; an integrator (|λ| < :data:`ZERO_EIGENVALUE`) has no ζ or times."""
        p = mode_parameters(self.eigenvalue)
        if self.integrator:
            p.update(zeta_ratio=math.nan, t_half_s=math.nan, t_double_s=math.nan, time_constant_s=math.nan)
        return p

    def dominant(self, share=0.25, most=4):
        """'alpha 1.00, q 0.93' — the states with at least ``share`` of the largest component."""
        items = sorted(self.shape.items(), key=lambda kv: -kv[1])
        return ", ".join(f"{k} {v:.2f}" for k, v in items[:most] if v >= share)

    def row(self):
        kind = "oscillatory" if self.oscillatory else ("integrator" if self.integrator else "real")
        return {"name": self.name, "axis": self.axis, "kind": kind, **self.parameters(),
                "dominant_states": self.dominant()}


def _shape(vector, states, scales):
    z = np.asarray(vector) / scales
    mag = np.abs(z)
    k = int(np.argmax(mag))
    ref = z[k] / abs(z[k])
    mag = mag / mag[k]
    phase = np.degrees(np.angle(z / ref))
    return ({s: float(m) for s, m in zip(states, mag)},
            {s: float(p) if m > 1e-6 else 0.0 for s, p, m in zip(states, phase, mag)})


def _weight(shape, names):
    return sum(shape.get(s, 0.0) ** 2 for s in names)


def modes(lin):
    """The modes of a :class:`Linearisation`, named (module docstring), slowest last within each axis."""
    n_rb = len(RIGID_STATES)
    a_rb = lin.a[:n_rb, :n_rb]
    scales = mode_scales(RIGID_STATES, lin.trim.airspeed, lin.gravity)
    values, vectors = np.linalg.eig(a_rb)
    found = []
    for k, lam in enumerate(values):
        if lam.imag < -1e-12 * max(1.0, abs(lam)):
            continue                                        # the conjugate of a pair: one row per mode
        if abs(lam.imag) <= 1e-12 * max(1.0, abs(lam)):
            lam = complex(lam.real, 0.0)
        shape, phase = _shape(vectors[:, k], RIGID_STATES, scales)
        axis = "longitudinal" if _weight(shape, LONGITUDINAL) >= _weight(shape, LATERAL) else "lateral"
        found.append(Mode("", axis, complex(lam), shape, phase))
    _name_modes(found)
    if lin.a.shape[0] > n_rb:                               # servo poles: the diagonal of the servo block
        for j, s in enumerate(SERVO_STATES):
            i = n_rb + j
            shape = {t: (1.0 if t == s else 0.0) for t in lin.states}
            found.append(Mode(f"{s} servo", "actuator", complex(lin.a[i, i], 0.0), shape,
                              {t: 0.0 for t in lin.states}))
    order = {"longitudinal": 0, "lateral": 1, "actuator": 2}
    found.sort(key=lambda m: (order[m.axis], 0.0 if m.axis == "actuator" else -abs(m.eigenvalue)))
    return found


def _name_modes(found):
    """Name the rigid-body modes in place (module docstring)."""
    lon = [m for m in found if m.axis == "longitudinal"]
    lat = [m for m in found if m.axis == "lateral"]
    # the integrators: the slowest real root of each axis that is (nearly) a pure h or ψ
    for group, state, name, others in ((lon, "h", "altitude", ("alpha", "q", "theta")),
                                       (lat, "psi", "heading", ("beta", "p", "r", "phi"))):
        real = [m for m in group if not m.oscillatory and m.shape[state] >= 0.999
                and max(m.shape[s] for s in others) < 0.05]
        if real:
            min(real, key=lambda m: abs(m.eigenvalue)).name = name
    # longitudinal oscillatory pairs: short period (α, q dominate) or phugoid (V, θ dominate)
    osc = sorted((m for m in lon if m.oscillatory), key=lambda m: -abs(m.eigenvalue))
    for m in osc:
        m.name = "short period" if m.shape["alpha"] + m.shape["q"] > m.shape["V"] + m.shape["theta"] else "phugoid"
    if len(osc) == 2 and osc[0].name == osc[1].name:
        osc[0].name, osc[1].name = "short period", "phugoid"
    for m in lon:
        if not m.name:
            m.name = "short period (real)" if m.shape["alpha"] + m.shape["q"] > m.shape["V"] + m.shape["theta"] \
                else "phugoid (real)"
    # lateral: the oscillatory pair with the most sideslip and yaw rate is the Dutch roll
    osc = sorted((m for m in lat if m.oscillatory), key=lambda m: -(m.shape["beta"] + m.shape["r"]))
    for k, m in enumerate(osc):
        m.name = "Dutch roll" if k == 0 else "roll-spiral"
    real = sorted((m for m in lat if not m.oscillatory and not m.name), key=lambda m: m.eigenvalue.real)
    if len(real) >= 2:
        real[0].name, real[-1].name = "roll", "spiral"
        for m in real[1:-1]:
            m.name = "lateral (real)"
    elif len(real) == 1:
        real[0].name = "roll" if real[0].eigenvalue.real < -0.2 else "spiral"


def find_mode(found, name):
    """The first mode called ``name`` (None if there is none)."""
    return next((m for m in found if m.name == name), None)


def mode_table(found):
    """The modes as a pandas DataFrame (one row per mode, unit-suffixed columns)."""
    import pandas as pd
    return pd.DataFrame([m.row() for m in found])
