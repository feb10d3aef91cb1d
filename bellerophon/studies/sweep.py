"""Parameter sweeps (``bellerophon sweep``): a campaign whose inputs are the points of a 1-D or
2-D grid instead of random draws.

A sweep is a :class:`~bellerophon.montecarlo.campaign.Campaign` with ``sampling = "grid"`` whose
"dispersions" are :class:`GridAxis` objects, one per ``--param PATH=START:STOP:N``: the ``N``
values ``numpy.linspace(START, STOP, N)`` (both endpoints exact) of one scalar numeric vehicle key,
in its file unit. Run 0 is the nominal vehicle (with the ``--set`` overrides), and run ``k >= 1``
flies grid point ``k - 1`` counted row-major over the axes in ``--param`` order, the last axis
varying fastest (:func:`bellerophon.montecarlo.sampling.grid_indices`); a grid of ``N1 x N2``
points is a campaign of ``N1 * N2 + 1`` runs. Everything else is the Monte Carlo runner's
(:mod:`~bellerophon.montecarlo.runner`): parallel backends, chunk files, the lock, staging,
``--resume``, the progress bar and the tables ``runs.parquet`` / ``runs.csv`` (the grid
coordinates are the input columns, named by their dotted paths), ``summary.json`` and
``manifest.json``.

The campaign's ``text`` (so its SHA-256, which stamps every chunk and decides whether ``--resume``
may continue a directory) is a TOML rendering of what decides the rows: the vehicle file, the
axes, the ``--set`` overrides and the requirement (:func:`campaign_text`); the plotted columns,
jobs, backend and time limit are not part of it.

At the end the sweep's ``draw`` function (the command passes
:func:`bellerophon.commands.sweep.write_figures`: a curve per ``--plot`` column for a 1-D sweep, a
contour map for a 2-D one) writes its figures into the run directory, and ``summary.json`` gains
a ``sweep`` block (:func:`sweep_summary`): the grid, how many points meet the requirement, and
the best point for the first plotted column.

Every flag is checked before anything runs or is written; a problem is one
:class:`~bellerophon.errors.InputError` naming the flag (and the key): a path that is not a scalar
numeric key, a value outside the key's physical range (the ``Num`` of
:mod:`bellerophon.vehicle.launcher_schema`), non-integral points of an integer key, ``N < 2``, more than
:data:`MAX_AXES` axes or :data:`MAX_POINTS` points, malformed syntax.
"""
from __future__ import annotations

import dataclasses
import difflib
import functools
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bellerophon.errors import InputError

MAX_AXES = 2
"""Most ``--param`` axes: a 1-D or a 2-D sweep."""
MAX_POINTS = 1_000_000
"""Most grid points of one sweep."""
DEFAULT_REQUIREMENT_MIN = {"periapsis_alt_km": 300.0}
"""Requirement when neither ``--requirement-min`` nor ``--requirement-max`` is given: status orbit
and a periapsis of at least 300 km, as in ``campaigns/default.toml``."""
PARAM_SYNTAX = "PATH=START:STOP:N, e.g. stage1.isp_vac_s=270:290:5"


@dataclass(frozen=True)
class GridAxis:
    """One swept vehicle key: ``points_count`` values from ``start`` to ``stop``, both exact.

    Stands where a campaign has a :class:`~bellerophon.montecarlo.campaign.Dispersion` (``path``,
    ``column``, ``nominal``, ``describe``); :func:`bellerophon.montecarlo.sampling.draw_inputs`
    reads :attr:`points`.
    """

    path: str
    start: float
    stop: float
    points_count: int
    nominal: float
    axis: int = 0
    axes_count: int = 1

    @property
    def column(self):
        """Name of the input column: the dotted path (keeps the unit suffix at the end)."""
        return self.path

    @functools.cached_property
    def points(self):
        """The axis values (read-only float64), ``numpy.linspace(start, stop, points_count)``."""
        values = np.linspace(float(self.start), float(self.stop), int(self.points_count))
        values.setflags(write=False)
        return values

    def describe(self):
        """One line for the manifest: how this input was set."""
        step = (self.stop - self.start) / (self.points_count - 1)
        return (f"swept {self.path}: grid axis {self.axis + 1} of {self.axes_count}, {self.points_count} points "
                f"from {self.start:g} to {self.stop:g} (step {step:g}), replacing the nominal {self.nominal:g}")

    def table(self):
        """The axis as written in the sweep's summary: path, start, stop, points_count, nominal."""
        return {"path": self.path, "start": self.start, "stop": self.stop, "points_count": self.points_count,
                "nominal": self.nominal}


# --- flags ---------------------------------------------------------------------------------------

def _count(text):
    """'5', '1e3' -> int; None for anything else."""
    try:
        return int(text)
    except ValueError:
        try:
            value = float(text)
        except ValueError:
            return None
        return int(value) if value.is_integer() else None


def parse_param(text):
    """``'stage1.isp_vac_s=270:290:5'`` -> ``('stage1.isp_vac_s', 270.0, 290.0, 5)``.

    The syntax only (the vehicle is checked by :func:`grid_axes`): an InputError naming
    ``--param`` for a missing ``=``, not three ``:``-separated fields, a START or STOP that is not
    a finite number, an N that is not a whole number >= 2.
    """
    text = str(text)
    path, sep, spec = (s.strip() for s in text.partition("="))
    fields = [f.strip() for f in spec.split(":")]
    if not sep or not path or len(fields) != 3:
        raise InputError(None, "--param", f"{PARAM_SYNTAX}, got {text!r}")
    bounds = []
    for name, field in zip(("START", "STOP"), fields[:2]):
        try:
            value = float(field)
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise InputError(None, f"--param {path}", f"{PARAM_SYNTAX}: {name} a finite number, got {field!r}")
        bounds.append(value)
    n = _count(fields[2])
    if n is None or n < 2:
        raise InputError(None, f"--param {path}", f"N >= 2 grid points per axis (a whole number), got {fields[2]!r}")
    return path, bounds[0], bounds[1], n


def _as_key_value(value, spec):
    """``value`` typed for the key's range check: an integral float as an int for an integer key."""
    if spec.integer and float(value).is_integer():
        return int(value)
    return value


def grid_axes(vehicle, params):
    """The :class:`GridAxis` of each ``--param`` text, checked against ``vehicle``.

    Raises
    ------
    InputError
        Naming ``--param`` (and the key): no axis, more than :data:`MAX_AXES`, a path given twice,
        a path that is not a scalar numeric key of the vehicle, START = STOP, a START or STOP
        outside the key's physical range, non-integral points of an integer key, more than
        :data:`MAX_POINTS` points.
    """
    from bellerophon.units import unit_of
    from bellerophon.vehicle.launcher_schema import key_spec
    from bellerophon.vehicle.schema import Num

    params = list(params)
    if not params:
        raise InputError(None, "--param", f"at least one axis, {PARAM_SYNTAX}")
    if len(params) > MAX_AXES:
        raise InputError(None, "--param", f"at most {MAX_AXES} axes (a 1-D or 2-D sweep), got {len(params)}")
    parsed = [parse_param(p) for p in params]
    numeric = vehicle.numeric_paths()
    axes, seen = [], set()
    for i, (path, start, stop, n) in enumerate(parsed):
        key = f"--param {path}"
        if path in seen:
            raise InputError(None, key, "each path on one axis only (it is given twice)")
        seen.add(path)
        spec = key_spec(path)
        if path not in numeric or not isinstance(spec, Num) or spec.size != 1:
            near = difflib.get_close_matches(path, numeric, n=1, cutoff=0.6)
            hint = f"; did you mean {near[0]!r}?" if near else ""
            raise InputError(None, key, f"a scalar numeric key of {vehicle.source} (a dotted path as written in "
                             f"the file){hint}")
        if start == stop:
            raise InputError(None, key, f"STOP different from START (an axis from {start:g} to {stop:g} is one point)")
        unit = unit_of(path.rsplit(".", 1)[-1])
        for name, value in (("START", start), ("STOP", stop)):
            if not spec.accepts(_as_key_value(value, spec)):
                raise InputError(None, key, f"values in {spec.interval(unit)}, the physical range of {path} "
                                 f"(bellerophon/vehicle/launcher_schema.py); {name} is {value:g}")
        axis = GridAxis(path=path, start=start, stop=stop, points_count=n, nominal=vehicle.get(path), axis=i,
                        axes_count=len(parsed))
        if spec.integer:
            pts = axis.points
            if not np.array_equal(pts, np.round(pts)):
                bad = float(pts[np.argmax(pts != np.round(pts))])
                raise InputError(None, key, f"whole-number points ({path} takes integers): {start:g} to {stop:g} "
                                 f"in {n} points gives {bad:g}; choose N so that (STOP - START) / (N - 1) is whole")
        axes.append(axis)
    total = math.prod(a.points_count for a in axes)
    if total > MAX_POINTS:
        raise InputError(None, "--param", f"at most {MAX_POINTS:,} grid points in one sweep, got {total:,} ("
                         + " x ".join(str(a.points_count) for a in axes) + ")")
    return tuple(axes)


def summary_column_names(n_stages):
    """The numeric summary columns of a vehicle of ``n_stages`` stages (what --plot and the
    requirement flags may name)."""
    from bellerophon.results.requirement import requirement_columns
    return requirement_columns(n_stages)


def _column(flag, name, n_stages):
    names = summary_column_names(n_stages)
    if name not in names:
        near = difflib.get_close_matches(name, names, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise InputError(None, flag, f"a summary column of the runs table{hint}, got {name!r}")
    return name


def parse_bound(text, flag, n_stages):
    """``'periapsis_alt_km=300'`` -> ``('periapsis_alt_km', 300.0)`` for ``flag``
    (``--requirement-min`` or ``--requirement-max``); InputError naming the flag otherwise."""
    col, sep, raw = (s.strip() for s in str(text).partition("="))
    try:
        value = float(raw)
    except ValueError:
        value = math.nan
    if not sep or not col or not math.isfinite(value):
        raise InputError(None, flag, f"COLUMN=VALUE with a finite VALUE, e.g. periapsis_alt_km=300, got {text!r}")
    return _column(flag, col, n_stages), value


def sweep_requirement(minimum=(), maximum=(), n_stages=3):
    """The :class:`~bellerophon.results.requirement.Requirement` of the flags
    ``--requirement-min`` / ``--requirement-max`` (``COLUMN=VALUE`` texts); neither given:
    status orbit and :data:`DEFAULT_REQUIREMENT_MIN`."""
    from bellerophon.results.requirement import parse_requirement

    lo = dict(parse_bound(t, "--requirement-min", n_stages) for t in minimum)
    hi = dict(parse_bound(t, "--requirement-max", n_stages) for t in maximum)
    if not lo and not hi:
        lo = dict(DEFAULT_REQUIREMENT_MIN)
    return parse_requirement(None, {"statuses": ["orbit"], "min": lo, "max": hi}, n_stages, where="--requirement")


def check_plots(plots, n_stages):
    """The ``--plot`` columns, each a numeric summary column, once (at least one)."""
    if not plots:
        raise InputError(None, "--plot", "at least one summary column to draw")
    return list(dict.fromkeys(_column("--plot", p, n_stages) for p in plots))


# --- the campaign --------------------------------------------------------------------------------

def _toml(value):
    """One TOML value (the --set values: numbers, booleans, strings, lists of them)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value == math.inf else "-inf" if value == -math.inf
                                                else repr(value))
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml(v) for v in value) + "]"
    return json.dumps(str(value))


def campaign_text(vehicle, axes, sets, requirement):
    """The sweep as TOML: what decides its rows (hashed into the campaign's SHA-256)."""
    lines = ["# bellerophon sweep: the grid campaign built from the command line", "[campaign]",
             'name = "sweep"', f"vehicle = {json.dumps(str(vehicle.source))}",
             f"runs = {math.prod(a.points_count for a in axes) + 1}", "seed = 0", 'sampling = "grid"', "",
             "[requirement]", "statuses = [" + ", ".join(json.dumps(s) for s in requirement.statuses) + "]"]
    for side, bounds in (("min", requirement.minimum), ("max", requirement.maximum)):
        if bounds:
            lines += [f"[requirement.{side}]"] + [f"{k} = {_toml(float(v))}" for k, v in bounds.items()]
    if sets:
        lines += ["", "[set]"] + [f"{json.dumps(k)} = {_toml(v)}" for k, v in sets.items()]
    for a in axes:
        lines += ["", "[[grid]]", f"path = {json.dumps(a.path)}", f"start = {_toml(float(a.start))}",
                  f"stop = {_toml(float(a.stop))}", f"points_count = {a.points_count}"]
    return "\n".join(lines) + "\n"


def sweep_campaign(vehicle_dir=None, params=(), sets=(), requirement_min=(), requirement_max=()):
    """The grid campaign of the ``bellerophon sweep`` flags, checked; nothing is flown or written.

    Parameters
    ----------
    vehicle_dir : str or Path, optional
        Vehicle directory (default: the shipped B1).
    params : sequence of str
        ``PATH=START:STOP:N`` per axis (1 or 2), :func:`parse_param`.
    sets : sequence of str
        ``KEY=VALUE`` fixed overrides (``--set``), applied to every run, the nominal run 0 included.
    requirement_min, requirement_max : sequence of str
        ``COLUMN=VALUE`` bounds (:func:`sweep_requirement`).

    Returns
    -------
    Campaign
        ``sampling = "grid"``, ``dispersions`` the :class:`GridAxis` tuple, ``runs`` the grid
        points + 1.
    """
    from bellerophon.montecarlo.campaign import Campaign
    from bellerophon.vehicle import load_vehicle, parse_override

    params = list(params)
    swept = {parse_param(p)[0] for p in params}     # the syntax first: a malformed flag costs no load
    if len(params) > MAX_AXES:
        raise InputError(None, "--param", f"at most {MAX_AXES} axes (a 1-D or 2-D sweep), got {len(params)}")
    fixed = dict(parse_override(s) for s in sets)
    for path in fixed:
        if path in swept:
            raise InputError(None, f"--set {path}", "a key that no --param sweeps (this one is swept)")
    vehicle = load_vehicle(vehicle_dir)
    if fixed:
        vehicle = vehicle.with_overrides(fixed, origin="--set")
    axes = grid_axes(vehicle, params)
    requirement = sweep_requirement(requirement_min, requirement_max, vehicle.n_stages)
    text = campaign_text(vehicle, axes, fixed, requirement)
    runs = math.prod(a.points_count for a in axes) + 1
    description = " x ".join(f"{a.path} {a.start:g}..{a.stop:g} ({a.points_count})" for a in axes)
    return Campaign(source=None, name="sweep", vehicle=vehicle, runs=runs, seed=0, dispersions=axes,
                    requirement=requirement, sampling="grid", description=description, text=text)


# --- results ---------------------------------------------------------------------------------------

def _sense(column, requirement):
    """'lowest' for a column the requirement bounds only from above, else 'highest'."""
    return "lowest" if column in requirement.maximum and column not in requirement.minimum else "highest"


def sweep_summary(table, campaign, plots):
    """The ``sweep`` block of summary.json: the grid, the points meeting the requirement, their
    status counts and the best point for the first plotted column (highest, or lowest for a column
    the requirement bounds only from above; among the points that meet the requirement, else among
    those whose status the requirement accepts)."""
    from bellerophon.tables import jsonable

    req = campaign.requirement
    points = table[table["run_id"] != 0]
    success = points["success"].to_numpy(dtype=bool)
    out = {"axes": [a.table() for a in campaign.dispersions],
           "shape": [a.points_count for a in campaign.dispersions],
           "points_count": int(campaign.runs - 1), "points_in_table": int(len(points)),
           "requirement": req.describe(), "meeting_requirement_count": int(success.sum()),
           "status_counts": {k: int(v) for k, v in points["status"].value_counts().sort_index().items()},
           "plots": list(plots), "best": None}
    if plots and len(points):
        col = plots[0]
        sense = _sense(col, req)
        values = points[col].to_numpy(dtype=float)
        pool, among = success & np.isfinite(values), "the points meeting the requirement"
        if not pool.any():
            pool = points["status"].isin(req.statuses).to_numpy() & np.isfinite(values)
            among = "the points with status " + " | ".join(req.statuses) + " (none meets the requirement)"
        if pool.any():
            cand = np.where(pool, values, -np.inf if sense == "highest" else np.inf)
            i = int(np.argmax(cand) if sense == "highest" else np.argmin(cand))
            row = points.iloc[i]
            out["best"] = {"column": col, "sense": sense, "among": among, "run_id": int(row["run_id"]),
                           "value": jsonable(float(row[col])), "status": str(row["status"]),
                           "success": bool(row["success"]),
                           "point": {a.column: float(row[a.column]) for a in campaign.dispersions}}
    return out


@dataclass(frozen=True)
class _Products:
    """The runner's ``products`` hook of a sweep: its figures and its summary block."""

    campaign: object
    plots: tuple
    draw: object

    def __call__(self, table, run_dir, summary):
        names = self.draw(table, self.campaign, self.plots, run_dir) if self.draw is not None else []
        summary["sweep"] = dict(sweep_summary(table, self.campaign, self.plots), figures=names)
        return names


def run_sweep(campaign, plots, options=None, draw=None, **settings):
    """Fly (or resume) a sweep campaign (:func:`sweep_campaign`) and draw its figures.

    Parameters
    ----------
    campaign : Campaign
        A grid campaign.
    plots : sequence of str
        Summary columns to draw (:func:`check_plots`); the first decides the best point.
    options : RunOptions, optional
        How to run it; ``**settings`` replace its fields (``jobs_count=1``, ``out_dir=...``).
    draw : callable, optional
        ``draw(table, campaign, plots, run_dir) -> [file names]``, called once the table is
        complete (e.g. :func:`bellerophon.commands.sweep.write_figures`); None draws nothing.

    Returns
    -------
    pandas.DataFrame
        The runs table (run 0 the nominal, then the grid points in row-major order).
    """
    from bellerophon.montecarlo.runner import RunOptions, run_campaign

    if campaign.sampling != "grid":
        raise ValueError("run_sweep needs a grid campaign (sweep_campaign)")
    plots = tuple(check_plots(plots, campaign.vehicle.n_stages))
    options = dataclasses.replace(options or RunOptions(), **settings)
    return run_campaign(campaign, dataclasses.replace(options, products=_Products(campaign, plots, draw)))


__all__ = ["GridAxis", "MAX_AXES", "MAX_POINTS", "check_plots", "grid_axes", "parse_param", "run_sweep",
           "sweep_campaign", "sweep_requirement", "sweep_summary"]
