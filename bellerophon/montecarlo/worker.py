"""Flying one chunk of runs: the function joblib ships to the workers (or calls in-process).

For each run of the chunk the worker applies the run's dispersed values to the nominal vehicle
(:meth:`~bellerophon.vehicle.Vehicle.with_overrides`, which re-validates it) and flies it with
``run_flight(vehicle, history_dt=..., wall_budget_s=..., dof=...)`` (``dof`` 6: rigid body, 3: point
mass; passed to any flight function that takes it, see :func:`flight_kwargs`). Every outcome is a row:

* a dispersed input the vehicle rejects, or a flight that raises: status ``error``, the exception
  in ``reason`` and its traceback in the ``traceback`` column (``errors.txt`` at the end);
* a flight that goes non-finite keeps the flight's own status ``non_finite``;
* a flight over its wall-time budget: the flight's compiled loop returns to Python every few
  milliseconds and raises :class:`~bellerophon.errors.FlightTimeout` once the budget is spent, in
  any process or thread (loky, Dask, in-process alike): status ``timeout``. In a local worker
  process a flight that has still not returned ``budget + hard_grace`` seconds later (stuck in
  C code where the budget is never checked) is stopped hard (:mod:`bellerophon.montecarlo.crash`).

Before the first budgeted flight, each process flies the campaign's nominal once (the warm-up),
so that loading the numba cache is not charged to a run. The warm-up has the campaign's budget
too: a nominal that does not finish within it is reported back (``timeout``) and the runs then
proceed, each timing out on its own budget.

A chunk goes out as plain data and comes back as plain data (:func:`chunk_columns`: numpy arrays
and lists, no DataFrame), and the pickled vehicle carries its tables, so a worker process imports
neither pandas nor pyarrow (0.3 s); only a chunk with a history builds a DataFrame.
"""
from __future__ import annotations

import functools
import json
import os
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bellerophon.errors import FlightTimeout, InputError
from bellerophon.montecarlo.crash import Marker, failed_row

_WARM = {}


@dataclass(frozen=True)
class FlightOptions:
    """How the workers fly (the part of the run options a worker needs)."""

    origin: Path | None = None
    """File named in the error of a rejected dispersed input (the campaign file)."""
    history_dt_s: float | None = None
    """History interval [s]; None for no history."""
    budget_s: float | None = None
    """Wall-time budget of one flight [s]; None for none."""
    flight: object = None
    """``flight(vehicle, history_dt=, wall_budget_s=[, dof=]) -> FlightResult``, a module-level
    function (default :func:`bellerophon.flight.simulate.run_flight`)."""
    dof: int = 6
    """Degrees of freedom of each flight: 6 (rigid body) or 3 (point mass), ``--dof``."""
    marker_dir: str | None = None
    """Where to keep the in-flight marker (local worker processes only)."""
    warm_up: bool = True
    """Fly the nominal once before the first budgeted flight."""


def one_line(text, limit=300):
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def flight_function(flight):
    if flight is not None:
        return flight
    from bellerophon.flight.simulate import run_flight
    return run_flight


@functools.lru_cache(maxsize=32)
def accepts_dof(flight):
    """Whether the flight function ``flight`` (None: run_flight) takes a ``dof`` keyword."""
    import inspect

    if flight is None:          # run_flight does; a campaign's parent need not import the flight stack to know
        return True
    try:
        params = inspect.signature(flight_function(flight)).parameters.values()
    except (TypeError, ValueError):
        return False
    return any(p.name == "dof" or p.kind is inspect.Parameter.VAR_KEYWORD for p in params)


def flight_kwargs(opts):
    """The keywords of one flight call: the history interval, the budget and, when the flight
    function takes it, ``dof`` (a function without it flies 6DOF; the runner refuses ``dof=3``
    for it before anything runs, :func:`bellerophon.montecarlo.runner.resolve`)."""
    kw = {"history_dt": opts.history_dt_s, "wall_budget_s": opts.budget_s}
    if opts.dof != 6 or accepts_dof(opts.flight):
        kw["dof"] = opts.dof
    return kw


def numeric_columns(n_stages, flight=None):
    """The summary columns of a row other than status and reason, and those a flight function
    adds (its ``extra_columns``, e.g. the margins of ``montecarlo --margins``)."""
    from bellerophon.results.requirement import requirement_columns
    return requirement_columns(n_stages, getattr(flight, "extra_columns", ()))


def preload():
    """What a fresh worker process spends its first second on, dispatched to each worker as the
    command starts (:func:`bellerophon.montecarlo.backends.prestart`): importing the flight code
    and the vehicle loader (numba, the compiled core; the vehicle arrives with its tables, so no
    pandas) and numba's own initialisation, done by the first call of any compiled function (0.3 s)."""
    import bellerophon.flight.simulate  # noqa: F401
    import bellerophon.vehicle  # noqa: F401
    from bellerophon.core.vec import norm3

    norm3((1.0, 0.0, 0.0))
    return os.getpid()


def warm_worker(vehicle, opts):
    """Fly the nominal once in this process, within the budget; returns (pid, 'ok' | 'timeout' |
    'error'). Only the first call per (vehicle, history or not, flight function, dof) flies."""
    key = (json.dumps(vehicle.data, sort_keys=True, default=str), opts.history_dt_s is not None, opts.flight,
           opts.dof)
    if key not in _WARM:
        try:
            flight_function(opts.flight)(vehicle, **flight_kwargs(opts))
            _WARM[key] = "ok"
        except FlightTimeout:
            _WARM[key] = "timeout"
        except Exception:  # noqa: BLE001 - the nominal's own failure shows in run 0's row
            _WARM[key] = "error"
    return os.getpid(), _WARM[key]


def fly_one(vehicle, run_id, overrides, opts, numeric, fly):
    """(row dict, history DataFrame or None) of one run; never raises (except KeyboardInterrupt,
    SystemExit)."""
    try:
        v = vehicle.with_overrides(overrides, origin=opts.origin) if overrides else vehicle
    except InputError as err:
        return failed_row(run_id, "error", one_line(f"invalid dispersed input: {err}"), numeric), None
    except Exception as err:  # noqa: BLE001 - a failure is data, not the end of the campaign
        row = failed_row(run_id, "error", one_line(f"invalid dispersed input: {type(err).__name__}: {err}"), numeric)
        row["traceback"] = traceback.format_exc()
        return row, None
    try:
        res = fly(v, **flight_kwargs(opts))
    except FlightTimeout as err:
        return failed_row(run_id, "timeout", one_line(err), numeric), None
    except Exception as err:  # noqa: BLE001
        where = traceback.extract_tb(err.__traceback__)[-1] if err.__traceback__ else None
        loc = f" (at {Path(where.filename).name}:{where.lineno} in {where.name})" if where else ""
        row = failed_row(run_id, "error", one_line(f"{type(err).__name__}: {err}{loc}"), numeric)
        row["traceback"] = traceback.format_exc()
        return row, None
    summary = res.summary
    row = {c: float(summary.get(c, np.nan)) for c in numeric}
    row.update(run_id=int(run_id), status=str(summary.get("status", "error")),
               reason=one_line(summary.get("reason", "")), traceback="")
    return row, (res.history if opts.history_dt_s else None)


def chunk_columns(rows, inputs, numeric):
    """The runs part of one chunk as columns, sorted by run id: run_id (int64), status, reason
    (lists of str), the inputs and the summary columns ``numeric`` (float64 arrays), traceback.

    ``inputs``: {"run_id": int64 array, input column: float64 array} with a value for every row's
    run (in any order; :func:`input_columns`).
    """
    rows = sorted(rows, key=lambda r: r["run_id"])
    ids = np.array([r["run_id"] for r in rows], dtype=np.int64)
    where = {int(r): i for i, r in enumerate(inputs["run_id"])}
    take = np.array([where[int(r)] for r in ids], dtype=np.int64)
    columns = {"run_id": ids, "status": [r["status"] for r in rows], "reason": [r["reason"] for r in rows]}
    for c, values in inputs.items():
        if c != "run_id":
            columns[c] = np.asarray(values, dtype=np.float64)[take]
    for c in numeric:
        columns[c] = np.array([r[c] for r in rows], dtype=np.float64)
    columns["traceback"] = [r["traceback"] for r in rows]
    return columns


def input_columns(inputs):
    """The inputs table of a chunk (:func:`bellerophon.montecarlo.sampling.draw_inputs`) as the
    plain columns :func:`run_chunk` takes."""
    return {"run_id": inputs.index.to_numpy(dtype=np.int64),
            **{c: inputs[c].to_numpy(dtype=np.float64) for c in inputs.columns}}


def run_chunk(vehicle, inputs, overrides, opts):
    """Fly a chunk of runs in this process.

    Parameters
    ----------
    vehicle : Vehicle
        The campaign's nominal vehicle.
    inputs : dict
        The chunk's drawn inputs (:func:`input_columns`): run ids and one array per input column.
    overrides : list of dict
        ``{path: value}`` per run of ``inputs``; an empty dict flies the nominal.
    opts : FlightOptions

    Returns
    -------
    columns : dict
        The chunk's rows (:func:`chunk_columns`).
    history : pandas.DataFrame or None
        ``run_id`` plus the history columns of every run of the chunk.
    """
    numeric = numeric_columns(vehicle.n_stages, opts.flight)
    fly = flight_function(opts.flight)
    marker = Marker(opts.marker_dir)
    if opts.budget_s is not None and opts.warm_up:
        marker.set(None)
        warm_worker(vehicle, opts)       # load the numba cache outside any run's budget
    rows, histories = [], []
    for run_id, changes in zip(inputs["run_id"].tolist(), overrides):
        marker.set(run_id)
        with marker.hard_stop(run_id, opts.budget_s):
            row, history = fly_one(vehicle, run_id, changes, opts, numeric, fly)
        rows.append(row)
        if history is not None and len(history):
            h = history.copy()
            h.insert(0, "run_id", np.full(len(h), run_id, dtype=np.int64))
            histories.append(h)
    marker.set(None)
    if not histories:
        return chunk_columns(rows, inputs, numeric), None
    import pandas as pd

    return chunk_columns(rows, inputs, numeric), pd.concat(histories, ignore_index=True)
