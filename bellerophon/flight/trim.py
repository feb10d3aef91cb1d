"""Trim: steady, wings-level, straight flight of an aircraft on the same compiled right-hand side.

Unknowns α, elevator δe and throttle τ (both engines alike), with β = 0, aileron = rudder = 0,
pitch θ = α + γ (γ = ``initial.flight_path_deg``), roll 0, at the [initial] airspeed, height
and heading (``--speed-m-per-s`` / ``--alt-m`` override them). Equations: the body-axis
derivatives u̇, ẇ of the air-relative velocity and q̇ from
:func:`bellerophon.core.aircraft.evaluate_aircraft` (u̇, ẇ: C_fb a + v_b × ω), solved by
scipy.optimize.least_squares within the control limits and then polished by Newton steps on
the same residual (docs/model.md §16.5). On the round Earth the level attitude turns with the
local horizontal; the lateral residuals that Earth rotation leaves (Coriolis, ~1e-3 m/s²) are
reported, not trimmed.

No trim (a limit reached before the residual vanishes) is an :class:`InputError` naming the
limit that binds, e.g. ``controls.throttle_max_ratio``.
"""
import math
from dataclasses import dataclass

import numpy as np

from bellerophon.core.aircraft import evaluate_aircraft
from bellerophon.core.state import Q_B2I, R_ECI, V_ECI, W_BI_B
from bellerophon.constants import G0, OMEGA_EARTH
from bellerophon.core.vec import add3, cross3, dcm_from_quat, mat_vec, scale3, sub3
from bellerophon.errors import InputError
from bellerophon.params.pack import si_section
from bellerophon.params.pack_aircraft import aircraft_models, initial_state

RESIDUAL_TOL = 1e-10        # largest |u̇|, |ẇ| [m/s²] and |q̇| [rad/s²] of a trim
ALPHA_RANGE_DEG = (-10.0, 25.0)


@dataclass(frozen=True)
class Trim:
    """A trimmed flight condition (SI)."""
    alpha: float                # [rad]
    pitch: float                # [rad]
    controls: tuple             # elevator, aileron, rudder [rad], throttle 1, 2 [-]
    thrust: float               # total [N]
    residual: float             # max |u̇|, |ẇ|, |q̇| at the trim
    lateral_residual: float     # max |v̇|, |ṗ|, |ṙ| (round Earth: Earth rotation) [SI]
    airspeed: float             # [m/s]
    alt: float                  # [m]

    @classmethod
    def from_dict(cls, d, file):
        """The Trim of a ``trim.json`` written by ``bellerophon trim`` (InputError naming ``file``)."""
        keys = ("airspeed_m_per_s", "alt_m", "alpha_deg", "pitch_deg", "elevator_deg", "throttle1_ratio",
                "throttle2_ratio", "thrust_kN", "residual", "lateral_residual")
        for k in keys:
            if not isinstance(d.get(k), (int, float)) or isinstance(d.get(k), bool) or not math.isfinite(d[k]):
                raise InputError(file, k, "a number (a trim.json written by bellerophon trim)")
        return cls(alpha=math.radians(d["alpha_deg"]), pitch=math.radians(d["pitch_deg"]),
                   controls=(math.radians(d["elevator_deg"]), 0.0, 0.0, float(d["throttle1_ratio"]),
                             float(d["throttle2_ratio"])),
                   thrust=d["thrust_kN"] * 1e3, residual=float(d["residual"]),
                   lateral_residual=float(d["lateral_residual"]), airspeed=float(d["airspeed_m_per_s"]),
                   alt=float(d["alt_m"]))

    def as_dict(self):
        """The trim in file units (what ``bellerophon trim`` prints and writes)."""
        return {"airspeed_m_per_s": self.airspeed, "alt_m": self.alt, "alpha_deg": math.degrees(self.alpha),
                "pitch_deg": math.degrees(self.pitch), "elevator_deg": math.degrees(self.controls[0]),
                "throttle1_ratio": self.controls[3], "throttle2_ratio": self.controls[4],
                "thrust_kN": self.thrust / 1e3, "residual": self.residual,
                "lateral_residual": self.lateral_residual}


def _body_derivatives(x, aircraft, core):
    """(u̇, v̇, ẇ, ṗ, q̇, ṙ): the body-axis derivative of the air-relative velocity and the body
    rates. Round Earth: relative to the rotating Earth, a_rel = a − 2ω_e × v_rel − ω_e × (ω_e × r)
    with v_rel = v − ω_e × r, seen from body axes turning at ω_b − C_ib ω_e (still air)."""
    out = evaluate_aircraft(0.0, x, aircraft, core)
    c_f2b = dcm_from_quat(tuple(x[Q_B2I:Q_B2I + 4]))
    w_b = tuple(x[W_BI_B:W_BI_B + 3])
    accel = out.accel
    if not core.env.flat_earth:
        r, v = tuple(x[R_ECI:R_ECI + 3]), tuple(x[V_ECI:V_ECI + 3])
        w_e = (0.0, 0.0, OMEGA_EARTH)
        v_rel = sub3(v, cross3(w_e, r))
        accel = sub3(sub3(accel, scale3(2.0, cross3(w_e, v_rel))), cross3(w_e, cross3(w_e, r)))
        w_b = sub3(w_b, mat_vec(c_f2b, w_e))
    acc_b = add3(mat_vec(c_f2b, accel), cross3(out.v_air_b, w_b))
    return np.array([acc_b[0], acc_b[1], acc_b[2], *out.wdot_b]), out


def _lift_shortfall(state, z, aircraft, core):
    """Why a trim that touched no bound failed: the most weight the aerodynamics and thrust carry
    over the α search range, (−Z_b cos α + T sin α)/(m g0), with the elevator and throttle where the
    search stopped — below 1 the speed is under the stall speed (the RCAM's lift falls past 14.5°)."""
    best, best_alpha = -math.inf, 0.0
    for alpha in np.radians(np.arange(ALPHA_RANGE_DEG[0], ALPHA_RANGE_DEG[1] + 1e-9, 0.25)):
        out = evaluate_aircraft(0.0, state((alpha, z[1], z[2])), aircraft, core)
        carried = out.load_factor * math.cos(alpha) + out.thrust * math.sin(alpha) / (aircraft.mass.mass * G0)
        if carried > best:
            best, best_alpha = carried, alpha
    return (f"no limit reached: at most {100.0 * best:.0f} % of the weight is carried, at alpha "
            f"{math.degrees(best_alpha):.2f} deg; fly faster")


def trim(vehicle, speed=None, alt=None):
    """Trim ``vehicle`` (an aircraft) at its [initial] condition, or at ``speed`` [m/s] and ``alt`` [m]."""
    from scipy.optimize import least_squares    # here, not at the top: a launcher's flight needs no scipy.optimize

    changes = {}
    if speed is not None:
        changes["initial.airspeed_m_per_s"] = speed
    if alt is not None:
        changes["initial.alt_m"] = alt
    if changes:
        vehicle = vehicle.with_overrides(changes, origin="--speed-m-per-s/--alt-m")
    aircraft, core = aircraft_models(vehicle)
    init = si_section(vehicle.data["initial"])
    gamma = init["flight_path"]
    ctl = aircraft.controls
    lo = np.array([math.radians(ALPHA_RANGE_DEG[0]), ctl.low[0], ctl.low[3]])
    hi = np.array([math.radians(ALPHA_RANGE_DEG[1]), ctl.high[0], ctl.high[3]])
    scale = np.array([1.0, 1.0, 1.0])

    def state(z):
        alpha, elevator, throttle = z
        return initial_state(vehicle, core.env, alpha, 0.0, alpha + gamma, (elevator, 0.0, 0.0, throttle, throttle))

    def residual(z):
        d = _body_derivatives(state(z), aircraft, core)[0]
        return np.array([d[0], d[2], d[4] * 100.0])       # q̇ weighted: rad/s² against m/s²

    z0 = np.clip(np.array([math.radians(2.0), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])]), lo, hi)
    sol = least_squares(residual, z0, bounds=(lo, hi), x_scale=scale, xtol=1e-15, ftol=1e-15, gtol=1e-15,
                        max_nfev=2000)
    z = sol.x
    for _ in range(8):                                      # Newton polish on the same residual
        f = residual(z)
        if np.max(np.abs(f)) < 1e-13:
            break
        jac = np.empty((3, 3))
        for k in range(3):
            dz = np.zeros(3)
            dz[k] = 1e-7
            jac[:, k] = (residual(z + dz) - residual(z - dz)) / 2e-7
        try:
            z_new = z - np.linalg.solve(jac, f)
        except np.linalg.LinAlgError:
            break
        if np.any(z_new < lo - 1e-12) or np.any(z_new > hi + 1e-12):
            break
        z = z_new
    d, out = _body_derivatives(state(z), aircraft, core)
    res = float(max(abs(d[0]), abs(d[2]), abs(d[4])))
    if not res <= RESIDUAL_TOL:
        names = ("angle of attack (trim search range "
                 f"{ALPHA_RANGE_DEG[0]:g} to {ALPHA_RANGE_DEG[1]:g} deg)", "controls.elevator_min_deg",
                 "controls.throttle_min_ratio")
        names_hi = (names[0], "controls.elevator_max_deg", "controls.throttle_max_ratio")
        bound = [names[k] if abs(z[k] - lo[k]) < 1e-9 else names_hi[k] for k in range(3)
                 if abs(z[k] - lo[k]) < 1e-9 or abs(z[k] - hi[k]) < 1e-9]
        where = f"{init['airspeed']:.2f} m/s at {init['alt']:.1f} m"
        if bound:
            key, limit = bound[0], f"the limit reached: {', '.join(bound)}"
        else:
            key, limit = "initial.airspeed_m_per_s", _lift_shortfall(state, z, aircraft, core)
        raise InputError(vehicle.source, key,
                         f"a trimmable condition: no steady level flight at {where} ({limit}; residual {res:.3g})")
    controls = (float(z[1]), 0.0, 0.0, float(z[2]), float(z[2]))
    return Trim(alpha=float(z[0]), pitch=float(z[0] + gamma), controls=controls, thrust=float(out.thrust),
                residual=res, lateral_residual=float(max(abs(d[1]), abs(d[3]), abs(d[5]))),
                airspeed=init["airspeed"], alt=init["alt"])


def read_trim_file(path, vehicle):
    """(vehicle flying from the trim in ``path``, Trim): the vehicle's airspeed and height set to
    the trim's, its start mode to ``trim``. A file that is not a trim, or one made for another
    vehicle file, is an InputError naming it."""
    import json
    from pathlib import Path

    path = Path(path)
    try:
        d = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise InputError(path, "--trim-file", f"a readable trim.json written by bellerophon trim ({err})") from None
    if not isinstance(d, dict):
        raise InputError(path, "--trim-file", "a JSON object written by bellerophon trim")
    if d.get("vehicle_file") != str(vehicle.source):
        raise InputError(path, "vehicle_file", f"a trim of {vehicle.source} (this one is of {d.get('vehicle_file')!r})")
    t = Trim.from_dict(d, path)
    flown = vehicle.with_overrides({"initial.airspeed_m_per_s": t.airspeed, "initial.alt_m": t.alt,
                                    "initial.start_mode": "trim"}, origin=path)
    return flown, t
