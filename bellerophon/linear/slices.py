"""Slices along a launcher's nominal ascent, and what is read from them: the margin table, the
closed-loop modes at given times, a Monte Carlo flight with its margins, and the vehicle's
[margins] requirement.

The nominal is flown once with a history at every autopilot tick; each slice takes the state of
the history row nearest its time (the nozzle from δ, κ; bias and scale removed), the integral
state zero (the sliding law is linear in it), and is linearised by
:func:`bellerophon.linear.tvc_loop.linearize`.
"""
import math

import numpy as np

from bellerophon.core.state import MASS, N_STATE_LAUNCHER, POWERED, Q_B2I, R_ECI, TVC_Y, TVC_Z, V_ECI, W_BI_B
from bellerophon.errors import InputError
from bellerophon.flight.output import MARGIN_COLUMNS
from bellerophon.flight.simulate import FlightResult, fly, run_flight
from bellerophon.linear.tvc_loop import AXES, closed_loop_stable, linearize, loop_transfer, margins, slice_modes
from bellerophon.params import pack
from bellerophon.params.types import Phase

MARGIN_COLUMN_NAMES = tuple(c.name for c in MARGIN_COLUMNS)
"""The summary columns that :func:`flight_with_margins` fills (a campaign requirement may bound them
when its runs fly with their margins)."""


MAX_SLICES = 10_000
"""Most slices one margin table may plan over a vehicle's burns (about 0.5 s of linearisation each)."""


def smallest_spacing(p):
    """The smallest slice spacing [s] worth planning for the packed vehicle ``p``: one powered
    autopilot tick (closer slices take the same history row), and at most :data:`MAX_SLICES`
    over the burns."""
    return max(p.tick_powered, sum(st.motor.burn_time for st in p.stages) / MAX_SLICES)


def refuse_open_loops(vehicle, p):
    """InputError naming every ``stageN.tvc.gain_scale`` that is 0 in the packed vehicle ``p``: that
    stage's nozzle does not move, so its TVC loop has nothing to close or break."""
    keys = [f"stage{k}.tvc.gain_scale" for k, st in enumerate(p.stages, start=1) if st.tvc.gain_scale == 0]
    if keys:
        raise InputError(vehicle.source, ", ".join(keys), "a TVC gain scale above 0 (with 0 the nozzle does not "
                                                          "move: no loop to close or break), got 0")


def packed_for_slicing(vehicle, every_s):
    """The packed ``vehicle``, once it is sliceable every ``every_s`` seconds: InputError when a
    stage's TVC gain scale is 0 (:func:`refuse_open_loops`) or ``every_s`` is below
    :func:`smallest_spacing` (naming ``--every-s``). Nothing is flown."""
    p = pack(vehicle)
    refuse_open_loops(vehicle, p)
    if every_s < smallest_spacing(p):
        raise InputError(None, "--every-s", f"at least {smallest_spacing(p):.6g} s for this vehicle (one autopilot "
                                            f"tick, {p.tick_powered:g} s, and at most {MAX_SLICES} slices over its "
                                            f"{sum(st.motor.burn_time for st in p.stages):.2f} s of burns), "
                                            f"got {every_s!r}")
    return p


def nominal_slices(vehicle, every_s=5.0, at_s=()):
    """The nominal flight's state at slices of its powered flight: every ``every_s`` seconds of
    each burn from its ignition, each ignition, and the times ``at_s``; a list of
    (t, x, z, phase, stage) ready for :func:`~bellerophon.linear.tvc_loop.linearize` (z = 0: the law is linear in z).

    Raises :class:`~bellerophon.errors.InputError` before the nominal is flown as
    :func:`packed_for_slicing` does, and before any slice is linearised when a time of ``at_s`` lies outside
    every burn the nominal flies (naming ``--at-s``)."""
    p = packed_for_slicing(vehicle, every_s)
    res = fly(p, history_dt=p.tick_powered)
    h = res.history
    s = res.summary
    burns = [(k, s[f"burnout_time_stage{k}_s"] - st.motor.burn_time, s[f"burnout_time_stage{k}_s"])
             for k, st in enumerate(p.stages, start=1) if math.isfinite(s[f"burnout_time_stage{k}_s"])]
    outside = [t for t in at_s if not any(t_ign <= t < t_bo for _, t_ign, t_bo in burns)]
    if outside:
        spans = ", ".join(f"stage {k} {t_ign:.2f} - {t_bo:.2f} s" for k, t_ign, t_bo in burns) or "none"
        raise InputError(None, "--at-s", f"times inside the nominal's burns ({spans}), got "
                                         + ", ".join(f"{t:g}" for t in outside))
    out = []
    for k, t_ign, t_bo in burns:
        stage = p.stages[k - 1]
        times = list(np.arange(t_ign, t_bo - 1e-6, every_s)) + [t for t in at_s if t_ign <= t < t_bo]
        phase = Phase(kind=POWERED, stage=k, t_ignition=t_ign, t_end=t_bo, tick=p.tick_powered,
                      steps_per_tick=p.steps_per_tick, apoapsis_lead=-1.0, log_every=0)
        for t in sorted(set(round(t, 9) for t in times)):
            row = h.iloc[int(np.argmin(np.abs(h["t_s"].to_numpy() - t)))]
            if row["stage"] != k:
                continue
            out.append((float(row["t_s"]), _state_from_row(row, p.stages[k - 1]), np.zeros(3), phase, stage))
    return p, out


def _state_from_row(row, stage):
    """The state vector of a history row (the nozzle from δ, κ; bias and scale removed)."""
    x = np.zeros(N_STATE_LAUNCHER)
    x[R_ECI:R_ECI + 3] = [row["r_eci_x_m"], row["r_eci_y_m"], row["r_eci_z_m"]]
    x[V_ECI:V_ECI + 3] = [row["v_eci_x_m_per_s"], row["v_eci_y_m_per_s"], row["v_eci_z_m_per_s"]]
    x[Q_B2I:Q_B2I + 4] = [row["q0"], row["q1"], row["q2"], row["q3"]]
    x[W_BI_B:W_BI_B + 3] = np.radians([row["w_bi_b_x_deg_per_s"], row["w_bi_b_y_deg_per_s"],
                                       row["w_bi_b_z_deg_per_s"]])
    x[MASS] = row["mass_kg"]
    delta, kappa = math.radians(row["tvc_delta_deg"]), math.radians(row["tvc_kappa_deg"])
    tvc = stage.tvc
    x[TVC_Y] = (delta * math.cos(kappa) - tvc.bias_y) / tvc.gain_scale
    x[TVC_Z] = (delta * math.sin(kappa) - tvc.bias_z) / tvc.gain_scale
    return x


def margin_table(vehicle, every_s=5.0, at_s=()):
    """(DataFrame with one row per slice and axis, {(t, axis): loop transfer}) of a launcher's
    nominal ascent (columns with unit suffixes)."""
    import pandas as pd

    p, slices = nominal_slices(vehicle, every_s, at_s)
    rows, loops = [], {}
    for t, x, z, phase, stage in slices:
        sl = linearize(t, x, z, phase, stage, p.core)
        stable = closed_loop_stable(sl)
        for axis in AXES:
            sys = loop_transfer(sl, axis)
            m = margins(sys)
            loops[(t, axis)] = sys
            rows.append({"t_s": t, "stage": sl.stage, "axis": axis, "gain_margin_dB": m.gain_margin_db,
                         "gain_margin_low_dB": m.gain_margin_low_db, "phase_margin_deg": m.phase_margin_deg,
                         "phase_crossover_rad_per_s": m.phase_crossover,
                         "gain_crossover_rad_per_s": m.gain_crossover, "delay_margin_s": m.delay_margin,
                         "in_boundary_layer": sl.in_boundary_layer, "closed_loop_stable": stable})
    return pd.DataFrame(rows), loops


MC_SLICE_EVERY_S = 10.0
"""Slice spacing of ``montecarlo --margins`` when the vehicle's [margins] table gives none [s]."""


def flight_with_margins(vehicle, history_dt=None, wall_budget_s=None, dof=6):
    """The flight of :func:`bellerophon.flight.simulate.run_flight` with the margin columns of its
    summary filled: the smallest margins over slices every ``margins.slice_every_s`` (default
    :data:`MC_SLICE_EVERY_S`) of this vehicle's own ascent (``bellerophon montecarlo --margins``).
    A flight that does not reach a burn keeps NaN."""
    res = run_flight(vehicle, history_dt=history_dt, wall_budget_s=wall_budget_s, dof=dof)
    every = float(vehicle.data.get("margins", {}).get("slice_every_s", MC_SLICE_EVERY_S))
    table, _ = margin_table(vehicle, every)
    summary = dict(res.summary)
    if len(table):
        summary.update(min_phase_margin_deg=float(table["phase_margin_deg"].min()),
                       min_gain_margin_dB=float(table["gain_margin_dB"].min()),
                       max_gain_margin_low_dB=float(table["gain_margin_low_dB"].max()),
                       min_delay_margin_s=float(table["delay_margin_s"].min()))
    return FlightResult(summary, res.history)


flight_with_margins.extra_columns = MARGIN_COLUMN_NAMES      # the runs table's extra columns


def margin_bounds(limits):
    """(minimum, maximum): bounds on the margin summary columns that a vehicle's ``[margins]``
    ``limits`` set, as :func:`requirement_checks` reads them: the smallest phase margin and the
    smallest upper gain margin at least their limits, and the lower gain margin at least the gain
    limit below 0 dB."""
    low, high = {}, {}
    if "phase_margin_min_deg" in limits:
        low["min_phase_margin_deg"] = float(limits["phase_margin_min_deg"])
    if "gain_margin_min_dB" in limits:
        low["min_gain_margin_dB"] = float(limits["gain_margin_min_dB"])
        high["max_gain_margin_low_dB"] = -float(limits["gain_margin_min_dB"])
    return low, high


def requirement_checks(table, vehicle):
    """Rows of ``table`` below the vehicle's [margins] requirement (empty without one), with
    the margin that is short."""
    req = vehicle.data.get("margins", {})
    short = []
    for _, r in table.iterrows():
        if "gain_margin_min_dB" in req and r["gain_margin_dB"] < req["gain_margin_min_dB"]:
            short.append((r["t_s"], r["axis"], "gain_margin_dB", r["gain_margin_dB"], req["gain_margin_min_dB"]))
        if "gain_margin_min_dB" in req and -r["gain_margin_low_dB"] < req["gain_margin_min_dB"]:
            short.append((r["t_s"], r["axis"], "gain_margin_low_dB", r["gain_margin_low_dB"], -req["gain_margin_min_dB"]))
        if "phase_margin_min_deg" in req and r["phase_margin_deg"] < req["phase_margin_min_deg"]:
            short.append((r["t_s"], r["axis"], "phase_margin_deg", r["phase_margin_deg"], req["phase_margin_min_deg"]))
    return short


def launcher_modes(vehicle, at_s):
    """The closed-loop modes (:func:`bellerophon.linear.tvc_loop.slice_modes`) of a launcher at the
    times ``at_s`` of its nominal burns, each row with the slice's time and stage."""
    p, slices = nominal_slices(vehicle, every_s=math.inf, at_s=tuple(at_s))
    rows = []
    for t, x, z, phase, stage in slices:
        if not any(abs(t - a) < phase.tick for a in at_s):
            continue
        sl = linearize(t, x, z, phase, stage, p.core)
        rows += [{"t_s": t, "stage": sl.stage, **row} for row in slice_modes(sl)]
    return rows
