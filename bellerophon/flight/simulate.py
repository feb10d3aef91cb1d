"""One flight: phases and staging in Python, each phase flown by the compiled loop.

Sequence for stage k (docs/model.md §6.2): ignition (at release, after a delay, at a fixed time,
or when the time to apoapsis falls to a share of the burn time) -> burn to burnout (the phase
ends exactly at the burn time) -> optional attached coast -> separation (mass drops to the
next configuration's full mass, the fairing goes with its stage, the CG jump moves the state:
r += C_b2i Δr, v += C_b2i (w × Δr); the new nozzle starts centred) -> coast to the next
ignition. The orbit is taken from the inertial state at the end of the flight: the last burnout,
or the end of its separation coast (docs/model.md §9).
"""
import math

import numpy as np

from bellerophon.constants import G0, MU_EARTH, OMEGA_EARTH, R_EQUATORIAL, R_SEED, WGS84_A
from bellerophon.core import vec
from bellerophon.core.earth import ecef_to_geodetic, eci_to_ecef_position
from bellerophon.core.integrate import fly_phase
from bellerophon.core.log import N_LOG, LogRow, write_log_row
from bellerophon.core.orbit import orbit_elements
from bellerophon.core.state import (COAST, IMPACT, IMPULSE, LOSS_OF_CONTROL, MASS, N_CMD, N_STATS, NON_FINITE,
                                    PHASE_END, POWERED, Q_B2I, R_ECI, S_MAX_ALPHA, S_MAX_ALPHA_AIR, S_MAX_ATT_ERR,
                                    S_MAX_DELTA, S_MAX_QBAR, S_MAX_QBAR_ALPHA, S_SAT_TIME, TVC_Y, TVC_Z, V_ECI,
                                    W_BI_B)
from bellerophon.errors import InputError
from bellerophon.flight import footprint
from bellerophon.flight.aircraft_flight import run_aircraft
from bellerophon.flight.history import check_history_dt
from bellerophon.flight.output import HISTORY_COLUMNS, summary_columns, to_output
from bellerophon.flight.slices import FlightResult, HistoryLog, WallClock, fly_slices
from bellerophon.params import pack
from bellerophon.params.types import Phase
from bellerophon.vehicle import load_vehicle

TERMINAL = {IMPACT: "impact", LOSS_OF_CONTROL: "loss_of_control", NON_FINITE: "non_finite"}


class _Flight:
    """Mutable bookkeeping of one flight between compiled phases."""

    def __init__(self, p, history_dt, wall_budget_s, point_mass=False):
        self.p = p
        self.x = p.x0.copy()
        self.u = np.zeros(N_CMD)
        self.t = 0.0
        self.stats = np.zeros(N_STATS)
        self.history_dt = history_dt
        self.log = HistoryLog(p.max_flight_time, history_dt, N_LOG)
        self.status, self.reason = None, ""
        self.clock = WallClock(wall_budget_s)
        self.released = {}          # stage k -> the state it separated with (flight/footprint.py, §6.3)
        self.point_mass = point_mass

    def phase(self, kind, k, t_end, t_ign=0.0, apo_lead=-1.0):
        """Fly stage k's configuration until t_end (or the event); returns the phase status.

        Flown in slices (:func:`bellerophon.flight.slices.fly_slices`): the wall-time budget and
        the history cap are checked between them.
        """
        p = self.p
        if self.point_mass:
            tick_dt = p.tick_point_mass_powered if kind == POWERED else p.tick_point_mass_coast
        elif kind == POWERED:
            tick_dt = p.tick_powered
        elif np.linalg.norm(self.x[R_ECI:R_ECI + 3]) - WGS84_A > p.core.env.aero_off_alt:
            tick_dt = p.tick_vacuum_coast     # above the air, the same criterion as core.dynamics.evaluate
        else:
            tick_dt = p.tick_coast
        phase = Phase(kind=kind, stage=k, t_ignition=t_ign, t_end=min(t_end, p.max_flight_time), tick=tick_dt,
                      steps_per_tick=p.steps_per_tick, apoapsis_lead=apo_lead,
                      log_every=max(1, round(self.history_dt / tick_dt)) if self.history_dt else 0,
                      point_mass=self.point_mass)
        self.t, status = fly_slices(fly_phase, self.x, self.u, self.stats, self.log, self.t, phase,
                                    p.stages[k - 1], p.core, self.clock)
        if status in TERMINAL:
            self.status = TERMINAL[status]
            self.reason = f"{TERMINAL[status].replace('_', ' ')} at t = {self.t:.2f} s during stage {k} " + \
                          ("burn" if kind == POWERED else "coast")
        elif status == PHASE_END and self.t >= p.max_flight_time and kind == COAST:
            self.status, self.reason = "timeout_coast", f"no ignition of stage {k} before max_flight_time_s"
        return status

    def separate(self, k):
        """Drop stage k: jump the state to the CG of configuration k+1, full mass, nozzle centred."""
        self.released[k] = footprint.release_state(self.t, self.x)   # before the CG jump: the spent stage's start
        old, new = self.p.stages[k - 1].mass, self.p.stages[k].mass
        dr_b = (-(new.cg_full_station - old.cg_empty_station), new.cg_offset_y - old.cg_offset_y,
                new.cg_offset_z - old.cg_offset_z)
        q = tuple(self.x[Q_B2I:Q_B2I + 4])
        w = tuple(self.x[W_BI_B:W_BI_B + 3])
        self.x[R_ECI:R_ECI + 3] += vec.quat_rotate(q, dr_b)
        self.x[V_ECI:V_ECI + 3] += vec.quat_rotate(q, vec.cross3(w, dr_b))
        self.x[MASS] = new.m_full
        self.x[TVC_Y] = self.x[TVC_Z] = 0.0


def run_flight(vehicle, history_dt=None, wall_budget_s=None, dof=6):
    """Fly the vehicle once.

    ``dof``: 6 (rigid body, autopilot and TVC) or 3 (point mass: the attitude follows the steering
    command, flown at ``simulation.point_mass_rate_*_Hz``; the same tables, the attitude columns are
    the command's and the TVC columns zero).
    ``history_dt`` [s]: history sample interval (None: no history; see :func:`check_history_dt`).
    ``wall_budget_s`` [s]: raise :class:`~bellerophon.errors.FlightTimeout` once the flight has
    taken this much wall time (None: no limit); checked every few milliseconds, in any thread.
    An aircraft (``kind = "aircraft"``) flies :func:`bellerophon.flight.aircraft_flight.run_aircraft`
    (6DOF only).
    """
    if vehicle.kind == "aircraft":
        if dof != 6:
            raise InputError(None, "--dof", f"6 for an aircraft (the point-mass mode is a launcher's), got {dof!r}")
        return run_aircraft(vehicle, history_dt, wall_budget_s)
    return fly(pack(vehicle), history_dt, wall_budget_s, dof)


def run_nominal(vehicle_dir=None, overrides=(), history_dt=0.1, dof=6):
    """Load a vehicle (default B1), apply ``KEY=VALUE`` overrides (or a ``{key: value}`` mapping)
    and fly it once; returns (vehicle, :class:`FlightResult`). Arguments as :func:`run_flight`."""
    vehicle = load_vehicle(vehicle_dir, overrides)
    return vehicle, run_flight(vehicle, history_dt=history_dt, dof=dof)


def fly(p, history_dt=None, wall_budget_s=None, dof=6):
    """Fly packed parameters (:func:`bellerophon.params.pack`, possibly edited, e.g. by a steering
    optimiser); arguments and result as :func:`run_flight`."""
    check_history_dt(history_dt, p.max_flight_time, key="history_dt")
    if dof not in (3, 6):
        raise InputError(None, "--dof", f"3 (point mass) or 6 (rigid body), got {dof!r}")
    f = _Flight(p, history_dt, wall_budget_s, point_mass=dof == 3)
    n = len(p.stages)
    per_stage = {}
    for k in range(1, n + 1):
        mode, value = p.events[k - 1].ignition_mode, p.events[k - 1].ignition_value
        if mode == "delay":
            f.phase(COAST, k, f.t + value)
        elif mode == "time":
            f.phase(COAST, k, max(f.t, value))
        elif mode == "apoapsis":
            f.phase(COAST, k, p.max_flight_time, apo_lead=value * p.stages[k - 1].motor.burn_time)
        if f.status:
            break
        m0, t_ign = f.x[MASS], f.t
        f.x[IMPULSE] = 0.0
        f.phase(POWERED, k, t_ign + p.stages[k - 1].motor.burn_time, t_ign=t_ign)
        burned = m0 - f.x[MASS]
        per_stage[k] = (f.x[IMPULSE] / (G0 * burned) if burned > 0 else math.nan, f.x[MASS], f.t)
        if f.status:
            break
        if p.events[k - 1].separation_delay > 0:
            f.phase(COAST, k, f.t + p.events[k - 1].separation_delay)
            if f.status:
                break
        if k < n:
            f.separate(k)
    last = n if f.status is None else k
    if history_dt:
        f.log.make_room()
        final = Phase(kind=COAST, stage=last, t_ignition=0.0, t_end=f.t, tick=p.tick_coast,
                      steps_per_tick=p.steps_per_tick, apoapsis_lead=-1.0, log_every=0, point_mass=f.point_mass)
        write_log_row(f.log.rows, f.log.n, f.t, f.x, f.u, final, p.stages[last - 1], p.core,
                      math.nan, math.nan, math.nan, (0.0, 0.0, 0.0))
        f.log.n += 1
    summary = _summary(f, n, per_stage, p)
    history = _history(f.log.filled()) if history_dt else None
    return FlightResult(summary, history)


def _summary(f, n_stages, per_stage, p):
    x = f.x
    r, v = tuple(x[R_ECI:R_ECI + 3]), tuple(x[V_ECI:V_ECI + 3])
    finite = bool(np.all(np.isfinite(x)))
    nan = math.nan
    if finite:
        sma, ecc, inc, _, _, _, r_p, r_a, _, period = orbit_elements(r, v, MU_EARTH)
        alt = ecef_to_geodetic(eci_to_ecef_position(r, p.core.env.greenwich_angle + OMEGA_EARTH * f.t))[2]
    else:
        sma = ecc = inc = r_p = r_a = period = alt = nan
    status, reason = f.status, f.reason
    if status is None and not finite:       # a NaN made in the last step of the last phase
        status, reason = "non_finite", f"non-finite state at the end of the flight (t = {f.t:.2f} s)"
    if status is None or status == "timeout_coast":
        if ecc >= 1.0:
            status, reason = "escape", reason or "hyperbolic orbit at final burnout"
        elif r_p - R_EQUATORIAL < p.orbit_min_periapsis_alt:
            status = "suborbital"
            reason = reason or f"periapsis {(r_p - R_EQUATORIAL) / 1e3:.1f} km below orbit_min_periapsis_alt_km"
        else:
            status, reason = "orbit", f"orbit {(r_p - R_EQUATORIAL) / 1e3:.1f} x {(r_a - R_EQUATORIAL) / 1e3:.1f} km"
    s = f.stats
    si = {
        "status": status, "reason": reason,
        "periapsis_alt": r_p - R_EQUATORIAL, "apoapsis_alt": r_a - R_EQUATORIAL, "periapsis_alt_seed": r_p - R_SEED,
        "eccentricity": ecc, "inclination": inc, "sma": sma, "period": period,
        "final_mass": x[MASS], "flight_time": f.t, "insertion_alt": alt,
        "insertion_speed": float(np.linalg.norm(x[V_ECI:V_ECI + 3])),
        "max_qbar": s[S_MAX_QBAR], "max_alpha": s[S_MAX_ALPHA], "max_alpha_air": s[S_MAX_ALPHA_AIR],
        "max_qbar_alpha": s[S_MAX_QBAR_ALPHA], "max_tvc_delta": s[S_MAX_DELTA],
        "tvc_saturated_time": s[S_SAT_TIME], "max_attitude_error": s[S_MAX_ATT_ERR],
    }
    for k in range(1, n_stages + 1):
        si[f"isp_stage{k}"], si[f"burnout_mass_stage{k}"], si[f"burnout_time_stage{k}"] = per_stage.get(k, (nan,) * 3)
    si.update(footprint.summary_values(p, f.released, n_stages))   # the spent bodies' fall, docs/model.md §6.3
    out = to_output(summary_columns(n_stages), si)
    return {c: (v if isinstance(v, str) else float(v)) for c, v in out.items()}


def _history(log):
    """Log rows (SI, :class:`~bellerophon.core.log.LogRow` order) -> DataFrame of the history columns."""
    import pandas as pd

    df = pd.DataFrame(to_output(HISTORY_COLUMNS, dict(zip(LogRow._fields, log.T))))
    df["stage"] = df["stage"].astype(int)
    return df
