"""Steering generation (`bellerophon steer`): the pitch program for a target orbit, instead of one tuned by hand.

The free parameters are the pitch angles of chosen rows of the vehicle's steering table (the
times stay) and, for every stage ignited at apoapsis, its ``ignition_apoapsis_lead_ratio``.
They are found with the point-mass flight (``dof=3``, docs/model.md §13: about 4 ms a flight)
by bounded nonlinear least squares (``scipy.optimize.least_squares``, trust-region reflective)
on the residuals

    (r_p − r_p*)/10 km,  (r_a − r_a*)/10 km,  [(i − i*)/0.1°],
    max(0, α_air − α_max)/1°,  max(0, q̄α − q̄α_max)/1000 Pa°,  max(0, θ_k+1 − θ_k)/1° per knot pair

so the orbit is met where it can be and the limits (angle of attack over the whole
atmospheric flight, the separation coasts included, q̄·α, and a pitch program that never
pitches back up) hold as soft constraints. With more free values than targets the problem is
underdetermined; the trust-region steps keep the solution near the start. A solid
motor burns all its propellant, so "the least error" is the objective: the propellant left is
zero whatever the steering. The result is flown again in the 6DOF, and written as a steering
table plus a copy of the vehicle that uses it (``bellerophon nominal OUT/vehicle``); the 3DOF
and 6DOF results printed are flown from that written copy. The optimiser flies at most
``max_flights`` 3DOF flights, its finite-difference Jacobians included; a 3DOF result more than
1 km (0.1 deg) off the target is a miss (:func:`target_miss`). Refused up front: a vehicle that is
not a launcher, limits and inclinations that make no sense or that the launch site cannot reach,
duplicate knots, and an output directory that would overwrite or delete a vehicle (:func:`check_out`).
"""
import math
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.optimize import OptimizeResult, least_squares

from bellerophon.errors import InputError
from bellerophon.flight.simulate import fly, run_flight
from bellerophon.params import pack
from bellerophon.tables import prepare_out_dir, write_json, write_text
from bellerophon.vehicle import load_vehicle

SCALE_KM = 10.0          # residual scale of periapsis and apoapsis [km]
SCALE_INC_DEG = 0.1      # of inclination [deg]
SCALE_ALPHA_DEG = 1.0    # of an angle-of-attack excess [deg]
SCALE_QALPHA = 1000.0    # of a q̄·α excess [Pa deg]
FAILED = 1e3             # residual of a flight that does not give an orbit summary
MISS_KM = 1.0            # a 3DOF orbit further than this from the target periapsis or apoapsis misses it
MISS_DEG = 0.1           # and from the target inclination


@dataclass(frozen=True)
class Target:
    periapsis_alt_km: float
    apoapsis_alt_km: float
    inclination_deg: float | None = None
    max_alpha_air_deg: float | None = None
    max_qbar_alpha_Pa_deg: float | None = None


@dataclass
class Problem:
    """What is free: steering-table rows (their pitch) and apoapsis ignition leads."""
    params: object                  # the packed vehicle, FlightParams
    rows: list                      # steering-table rows whose pitch is free
    lead_stages: list               # stage numbers ignited at apoapsis
    pitch_index: np.ndarray         # pool indices of the free pitch values

    @classmethod
    def of(cls, vehicle, knots_s=None):
        p = pack(vehicle)._replace(spent=())    # the optimiser needs no spent-stage footprints
        tab = p.core.guidance.steering_table
        t = p.core.data[tab.start:tab.start + tab.n]
        pitch = np.degrees(p.core.data[tab.start + tab.n:tab.start + 2 * tab.n])
        if knots_s is None:         # every row after the vertical rise (pitch below 90 deg)
            rows = [i for i in range(tab.n) if pitch[i] < 90.0 - 1e-9]
        else:
            rows = []
            for k in knots_s:
                hit = np.flatnonzero(np.isclose(t, k, atol=1e-6))
                if not len(hit):
                    raise InputError(None, "--knots-s", f"times of rows of the steering table "
                                     f"({', '.join(f'{v:g}' for v in t)}), got {k:g}")
                if int(hit[0]) in rows:
                    raise InputError(None, "--knots-s", f"each steering-table row once, got {k:g} twice")
                rows.append(int(hit[0]))
        if not rows:
            raise InputError(None, "--knots-s", "at least one steering-table row to optimise")
        leads = [k + 1 for k, e in enumerate(p.events) if e.ignition_mode == "apoapsis"]
        return cls(p, rows, leads, tab.start + tab.n + np.array(rows))

    def x0(self):
        pitch = np.degrees(self.params.core.data[self.pitch_index])
        return np.concatenate([pitch, [self.params.events[k - 1].ignition_value for k in self.lead_stages]])

    def bounds(self):
        n, m = len(self.rows), len(self.lead_stages)
        return np.r_[np.full(n, -30.0), np.zeros(m)], np.r_[np.full(n, 90.0), np.ones(m)]

    def apply(self, x):
        """FlightParams with these free values (the pool is copied, nothing else is)."""
        p = self.params
        data = p.core.data.copy()
        data[self.pitch_index] = np.radians(x[:len(self.rows)])
        events = list(p.events)
        for k, lead in zip(self.lead_stages, x[len(self.rows):]):
            events[k - 1] = events[k - 1]._replace(ignition_value=float(lead))
        return p._replace(core=p.core._replace(data=data), events=tuple(events))


def residuals(summary, target, pitch_deg=()):
    """The least-squares residual vector of one flight summary and its free pitch knots, in
    time order (module docstring)."""
    if summary["status"] not in ("orbit", "suborbital", "escape") or not math.isfinite(summary["periapsis_alt_km"]):
        r = [FAILED, FAILED]
    else:
        r = [(summary["periapsis_alt_km"] - target.periapsis_alt_km) / SCALE_KM,
             (min(summary["apoapsis_alt_km"], 1e6) - target.apoapsis_alt_km) / SCALE_KM]
    if target.inclination_deg is not None:
        inc = summary["inclination_deg"]
        r.append((inc - target.inclination_deg) / SCALE_INC_DEG if math.isfinite(inc) else FAILED)
    if target.max_alpha_air_deg is not None:
        r.append(max(0.0, summary["max_alpha_air_deg"] - target.max_alpha_air_deg) / SCALE_ALPHA_DEG)
    if target.max_qbar_alpha_Pa_deg is not None:
        r.append(max(0.0, summary["max_qbar_alpha_Pa_deg"] - target.max_qbar_alpha_Pa_deg) / SCALE_QALPHA)
    r += [max(0.0, later - earlier) / SCALE_ALPHA_DEG for earlier, later in zip(pitch_deg[:-1], pitch_deg[1:])]
    return np.array(r)


class _FlightLimit(Exception):
    """The optimiser asked for a flight past its budget."""


def optimise(problem, target, x0=None, max_flights=1000, log=None):
    """Least squares from ``x0`` (default: the vehicle's own values), flying at most
    ``max_flights`` 3DOF flights, the finite-difference Jacobians' included; returns (x, 3DOF
    summary, scipy result, number of 3DOF flights flown). Stopped at the limit, x is the best
    point flown and the result says so (``success`` False)."""
    history, best, flown = [], {}, {}

    def fun(x):
        if len(history) >= max_flights:
            raise _FlightLimit
        s = fly(problem.apply(x), dof=3).summary
        r = residuals(s, target, x[:len(problem.rows)])
        history.append(float(np.dot(r, r)))
        flown[np.asarray(x, dtype=float).tobytes()] = s
        if not best or history[-1] < best["cost"]:
            best.update(cost=history[-1], x=np.array(x, dtype=float), summary=s)
        if log is not None and len(history) % 10 == 1:
            log(f"  flight {len(history):4d}: cost {history[-1]:.4g}, periapsis {s['periapsis_alt_km']:.1f} km, "
                f"apoapsis {s['apoapsis_alt_km']:.1f} km")
        return r

    start = problem.x0() if x0 is None else np.asarray(x0, dtype=float)
    lo, hi = problem.bounds()
    start = np.clip(start, lo, hi)
    try:
        res = least_squares(fun, start, bounds=(lo, hi), method="trf",
                            x_scale=np.r_[np.full(len(problem.rows), 10.0), np.full(len(problem.lead_stages), 0.1)],
                            diff_step=1e-4, max_nfev=max_flights, xtol=1e-10, ftol=1e-12, gtol=1e-10)
    except _FlightLimit:
        res = OptimizeResult(x=best["x"], cost=best["cost"] / 2, success=False,
                             message=f"the limit of {max_flights} 3DOF flights was reached (--max-flights)")
        return res.x, best["summary"], res, len(history)
    summary = flown.get(np.asarray(res.x, dtype=float).tobytes()) or fly(problem.apply(res.x), dof=3).summary
    return res.x, summary, res, len(history)


def target_miss(summary, target, tol_km=MISS_KM, tol_deg=MISS_DEG):
    """One line saying how ``summary`` misses ``target`` (periapsis and apoapsis by more than
    ``tol_km``, inclination by more than ``tol_deg``, or no orbit), or None when it is on target."""
    wanted = f"{target.periapsis_alt_km:g} x {target.apoapsis_alt_km:g} km" + (
        f", i = {target.inclination_deg:g} deg" if target.inclination_deg is not None else "")
    if summary["status"] != "orbit":
        return f"missed the target {wanted}: the 3DOF flight ends in {summary['status']}"
    off = [("periapsis", summary["periapsis_alt_km"] - target.periapsis_alt_km, tol_km, "km"),
           ("apoapsis", summary["apoapsis_alt_km"] - target.apoapsis_alt_km, tol_km, "km")]
    if target.inclination_deg is not None:
        off.append(("inclination", summary["inclination_deg"] - target.inclination_deg, tol_deg, "deg"))
    bad = [f"{name} off by {d:+.2f} {unit}" for name, d, tol, unit in off if not abs(d) <= tol]
    if not bad:
        return None
    return (f"missed the target {wanted}: the 3DOF orbit is {summary['periapsis_alt_km']:.2f} x "
            f"{summary['apoapsis_alt_km']:.2f} km, i = {summary['inclination_deg']:.3f} deg ({', '.join(bad)}; "
            f"tolerance {tol_km:g} km, {tol_deg:g} deg)")


def _steering_csv(vehicle, problem, x, target):
    """The steering table with the optimised pitch values, written to full precision."""
    table = vehicle.table("guidance.steering_table")
    pitch = np.asarray(table["pitch_deg"], dtype=float).copy()
    pitch[problem.rows] = x[:len(problem.rows)]
    lines = [f"# Generated by bellerophon steer for {target.periapsis_alt_km:g} x {target.apoapsis_alt_km:g} km"
             + (f", i = {target.inclination_deg:g} deg" if target.inclination_deg is not None else "")
             + f" from {vehicle.source.parent}; the 3DOF and 6DOF results are in steer.json",
             "t_s,pitch_deg,azimuth_deg"]
    lines += [f"{t!r},{p!r},{a!r}" for t, p, a in zip(map(float, table["t_s"]), map(float, pitch),
                                                       map(float, table["azimuth_deg"]))]
    return "\n".join(lines) + "\n"


def _write_vehicle(vehicle, problem, x, out, csv_text):
    """OUT/vehicle: the vehicle directory with the new steering table and ignition leads."""
    src = vehicle.source.parent
    dst = out / "vehicle"
    if dst.exists():
        shutil.rmtree(dst)
    shutil.copytree(src, dst)
    write_text(csv_text, dst / vehicle.get("guidance.steering_table"))
    text = (dst / vehicle.source.name).read_text()
    for k, lead in zip(problem.lead_stages, x[len(problem.rows):]):
        text = _set_toml_value(text, f"stage{k}", "ignition_apoapsis_lead_ratio", repr(float(lead)))
    write_text(text, dst / vehicle.source.name)
    return dst


def _set_toml_value(text, table, key, value):
    """Replace ``key = ...`` inside ``[table]`` of a TOML text, keeping its comment."""
    lines, inside = text.splitlines(keepends=True), False
    for i, line in enumerate(lines):
        stripped = line.strip()
        if stripped.startswith("["):
            inside = stripped == f"[{table}]"
        elif inside and stripped.split("=", 1)[0].strip() == key:
            comment = line[line.index("#"):] if "#" in line else "\n"
            lines[i] = f"{key} = {value}" + ("   " + comment if comment != "\n" else "\n")
            return "".join(lines)
    raise InputError(None, f"{table}.{key}", "a key of the vehicle file")


@dataclass(frozen=True)
class Steering:
    """What :func:`steer` found and wrote."""
    knots_s: list               # the free rows' times [s]
    pitch_deg: list             # their optimised pitch
    leads: dict                 # stage -> ignition_apoapsis_lead_ratio
    summary_3dof: dict          # flown from the written vehicle
    summary_6dof: dict
    converged: bool
    message: str
    flights_3dof: int
    cost: float
    miss: str | None            # how the 3DOF result misses the target (:func:`target_miss`), None on target
    elapsed_s: float
    vehicle_dir: object         # OUT/vehicle
    steering_csv: object        # OUT/steering.csv
    result_json: object         # OUT/steer.json


def steer(vehicle, target, out, knots_s=None, start_pitch_deg=None, max_flights=1000, log=None):
    """Optimise ``vehicle``'s pitch program for ``target`` (:class:`Target`), fly the result in
    3DOF and 6DOF from the written copy, and write OUT/vehicle/, OUT/steering.csv and
    OUT/steer.json into the directory ``out`` (created once the arguments are checked); returns
    a :class:`Steering`."""
    check_target(vehicle, target)
    if max_flights < 10:
        raise InputError(None, "--max-flights", f"at least 10 flights, got {max_flights}")
    if start_pitch_deg is not None and not -30.0 <= start_pitch_deg <= 90.0:
        raise InputError(None, "--start-pitch-deg", f"a pitch in [-30, 90] deg, got {start_pitch_deg:g}")
    check_out(vehicle, out)
    problem = Problem.of(vehicle, knots_s)
    out = prepare_out_dir(out)
    start = None
    if start_pitch_deg is not None:
        start = np.concatenate([np.full(len(problem.rows), start_pitch_deg), problem.x0()[len(problem.rows):]])
    t0 = time.perf_counter()
    if log is not None:
        log(f"steer: {len(problem.rows)} pitch knots at t = {', '.join(f'{t:g}' for t in _row_times(problem))} s"
            + (f", apoapsis ignition lead of stage(s) {', '.join(map(str, problem.lead_stages))}"
               if problem.lead_stages else ""))
    x, s3, res, flights = optimise(problem, target, start, max_flights, log)
    vehicle_dir = _write_vehicle(vehicle, problem, x, out, _steering_csv(vehicle, problem, x, target))
    written = load_vehicle(vehicle_dir)           # the check flies what was written
    s3, s6 = run_flight(written, dof=3).summary, run_flight(written, dof=6).summary
    elapsed = time.perf_counter() - t0
    miss = target_miss(s3, target)
    csv_path = out / "steering.csv"
    shutil.copyfile(vehicle_dir / vehicle.get("guidance.steering_table"), csv_path)
    leads = dict(zip(problem.lead_stages, map(float, x[len(problem.rows):])))
    result = {"target": target.__dict__, "knots_s": _row_times(problem), "pitch_deg": list(x[:len(problem.rows)]),
              "ignition_apoapsis_lead_ratio": {str(k): v for k, v in leads.items()},
              "flights_3dof": flights, "cost": float(2 * res.cost),
              "optimizer_message": res.message, "summary_3dof": s3, "summary_6dof": s6, "miss": miss, "elapsed_s": elapsed}
    json_path = write_json(result, out / "steer.json")
    return Steering(knots_s=_row_times(problem), pitch_deg=[float(v) for v in x[:len(problem.rows)]], leads=leads,
                    summary_3dof=s3, summary_6dof=s6, converged=bool(res.success), message=res.message,
                    flights_3dof=flights, cost=float(2 * res.cost), miss=miss, elapsed_s=elapsed, vehicle_dir=vehicle_dir,
                    steering_csv=csv_path, result_json=json_path)


def check_target(vehicle, target):
    """InputError unless ``vehicle`` is a launcher and ``target`` an orbit with limits that make sense
    and an inclination the launch site reaches flying straight (|latitude| to 180 − |latitude|)."""
    if vehicle.kind != "launcher":
        raise InputError(vehicle.source, "kind", f"a launcher (steer optimises a launcher's pitch program), "
                         f"got {vehicle.kind}")
    if not 0 < target.periapsis_alt_km <= target.apoapsis_alt_km < 1e5:
        raise InputError(None, "--periapsis-km/--apoapsis-km", "0 < periapsis <= apoapsis < 100000 km, got "
                         f"{target.periapsis_alt_km:g} and {target.apoapsis_alt_km:g}")
    if target.inclination_deg is not None:
        inc, lat = target.inclination_deg, abs(float(vehicle.get("launch.lat_deg")))
        if not 0.0 <= inc <= 180.0:
            raise InputError(None, "--inclination-deg", f"an inclination in [0, 180] deg, got {inc:g}")
        if not lat - 1e-9 <= inc <= 180.0 - lat + 1e-9:
            raise InputError(None, "--inclination-deg", f"an inclination the launch site at latitude "
                             f"{vehicle.get('launch.lat_deg'):g} deg reaches, in [{lat:g}, {180.0 - lat:g}] deg, "
                             f"got {inc:g}")
    if target.max_alpha_air_deg is not None and not 0.0 <= target.max_alpha_air_deg < math.inf:
        raise InputError(None, "--max-alpha-air-deg", f"a finite angle of attack >= 0 deg, "
                         f"got {target.max_alpha_air_deg:g}")
    if target.max_qbar_alpha_Pa_deg is not None and not 0.0 <= target.max_qbar_alpha_Pa_deg < math.inf:
        raise InputError(None, "--max-qbar-alpha-Pa-deg", f"a finite qbar x alpha >= 0 Pa deg, "
                         f"got {target.max_qbar_alpha_Pa_deg:g}")


def check_out(vehicle, out):
    """InputError unless writing OUT/steering.csv, OUT/steer.json and replacing OUT/vehicle/ leaves
    every vehicle, the input first, untouched: OUT may not hold a vehicle file, lie inside the input
    vehicle's directory, or have the input vehicle at or inside OUT/vehicle."""
    src, dst = vehicle.source.parent.resolve(), Path(out).resolve()
    if dst == src or src in dst.parents:
        raise InputError(out, "--out", f"a directory outside the input vehicle's directory {src} "
                         "(steer never writes into its own input)")
    if src.is_relative_to((dst / "vehicle").resolve()):
        raise InputError(out, "--out", f"a directory whose vehicle/ is not the input vehicle {src} "
                         "(steer replaces OUT/vehicle/ with the steered copy)")
    if (dst / "vehicle.toml").exists() or (dst / vehicle.source.name).exists():
        raise InputError(out, "--out", "a directory that holds no vehicle file (it has a vehicle.toml, "
                         "whose steering.csv steer would overwrite)")


def _row_times(problem):
    tab = problem.params.core.guidance.steering_table
    return [float(problem.params.core.data[tab.start + i]) for i in problem.rows]
