"""One aircraft flight (docs/model.md §16): trim when asked, fly the compiled loop, summarise.

The compiled loop (:func:`bellerophon.core.aircraft.fly_aircraft`) runs in slices
(:func:`bellerophon.flight.slices.fly_slices`), like a launcher's phases, so that a wall-time
budget and Ctrl-C stop any flight, and the history grows as it fills.
"""
import numpy as np

from bellerophon.core.aircraft import (A_MAX_AIRSPEED, A_MAX_ALPHA, A_MAX_ALT, A_MAX_BETA, A_MAX_LOAD,
                                       A_MIN_AIRSPEED, A_MIN_ALT, A_MIN_LOAD, N_AIRCRAFT_LOG, N_AIRCRAFT_STATS,
                                       AircraftLogRow, fly_aircraft, write_aircraft_row)
from bellerophon.core.state import AIRCRAFT, IMPACT, MASS, N_CMD, NON_FINITE
from bellerophon.flight.history import check_history_dt
from bellerophon.flight.output import AIRCRAFT_HISTORY_COLUMNS, aircraft_summary_columns, to_output
from bellerophon.flight.slices import FlightResult, HistoryLog, WallClock, fly_slices
from bellerophon.flight.trim import trim
from bellerophon.params.pack_aircraft import pack_aircraft
from bellerophon.params.types import Phase

STATUS = {IMPACT: "impact", NON_FINITE: "non_finite"}


def run_aircraft(vehicle, history_dt=None, wall_budget_s=None, trim_result=None):
    """Fly an aircraft vehicle once; a :class:`~bellerophon.flight.slices.FlightResult`.

    ``start_mode = "trim"`` trims first (:func:`bellerophon.flight.trim.trim`) unless
    ``trim_result`` is given. Arguments otherwise as :func:`bellerophon.flight.simulate.run_flight`.
    """
    if vehicle.data["initial"]["start_mode"] == "trim" and trim_result is None:
        trim_result = trim(vehicle)
    p = pack_aircraft(vehicle, trim_result)
    check_history_dt(history_dt, p.duration, key="history_dt")
    log_every = max(1, round(history_dt / p.tick)) if history_dt else 0
    phase = Phase(kind=AIRCRAFT, stage=0, t_ignition=0.0, t_end=p.duration, tick=p.tick,
                  steps_per_tick=p.steps_per_tick, apoapsis_lead=-1.0, log_every=log_every)
    x, u = p.x0.copy(), np.zeros(N_CMD)
    stats = np.array([-np.inf, np.inf, 0.0, 0.0, np.inf, -np.inf, np.inf, -np.inf])
    assert len(stats) == N_AIRCRAFT_STATS
    log = HistoryLog(p.duration, history_dt, N_AIRCRAFT_LOG)
    t, status = fly_slices(fly_aircraft, x, u, stats, log, 0.0, phase, p.aircraft, p.core, WallClock(wall_budget_s))
    if history_dt:
        log.make_room()
        write_aircraft_row(log.rows, log.n, t, x, u, p.aircraft, p.core)
        log.n += 1
    final = np.full((1, N_AIRCRAFT_LOG), np.nan)
    write_aircraft_row(final, 0, t, x, u, p.aircraft, p.core)
    end = dict(zip(AircraftLogRow._fields, final[0]))
    start = np.full((1, N_AIRCRAFT_LOG), np.nan)
    write_aircraft_row(start, 0, 0.0, p.x0, u, p.aircraft, p.core)
    alt_start = start[0][AircraftLogRow._fields.index("alt")]
    if status in STATUS:
        code, reason = STATUS[status], f"{STATUS[status].replace('_', ' ')} at t = {t:.2f} s"
    else:
        code, reason = "completed", f"flew {t:.2f} s"
    si = {"status": code, "reason": reason, "flight_time": t, "alt_change": end["alt"] - alt_start,
          "final_alt": end["alt"], "min_alt": stats[A_MIN_ALT], "max_alt": stats[A_MAX_ALT],
          "min_airspeed": stats[A_MIN_AIRSPEED], "max_airspeed": stats[A_MAX_AIRSPEED],
          "final_airspeed": end["airspeed"], "max_load_factor_ratio": stats[A_MAX_LOAD],
          "min_load_factor_ratio": stats[A_MIN_LOAD], "max_alpha": stats[A_MAX_ALPHA], "max_beta": stats[A_MAX_BETA],
          "final_pitch": end["pitch"], "final_roll": end["roll"], "final_yaw": end["yaw"],
          "final_lat": end["lat"], "final_lon": end["lon"], "fuel_used": p.x0[MASS] - x[MASS], "final_mass": x[MASS]}
    out = to_output(aircraft_summary_columns(), si)
    summary = {c: (v if isinstance(v, str) else float(v)) for c, v in out.items()}
    if trim_result is not None:
        summary["trim"] = trim_result.as_dict()
    history = None
    if history_dt:
        import pandas as pd     # for a history only: a worker process imports no pandas

        history = pd.DataFrame(to_output(AIRCRAFT_HISTORY_COLUMNS, dict(zip(AircraftLogRow._fields, log.filled().T))))
    return FlightResult(summary, history)
