"""The requirement a campaign's runs are judged by, and its one parser.

A run succeeds when its flight status is one of ``statuses`` and every bound on its summary
columns holds (a NaN value fails the bound). The campaign must show that the success probability
is at least ``success_ratio`` at confidence ``confidence_ratio`` (exact binomial bounds,
:mod:`bellerophon.results.stats`; practice of docs/model.md §12)::

    [requirement]
    success_ratio = 0.9986            # required probability of success, in (0, 1)
    confidence_ratio = 0.90           # confidence at which it must be demonstrated, in (0, 1)
    statuses = ["orbit"]              # flight statuses that can count as a success
    [requirement.min]                 # lower bounds on summary columns
    periapsis_alt_km = 300.0
    [requirement.max]                 # upper bounds (optional)
    tvc_saturated_time_s = 5.0

:func:`parse_requirement` reads this table from a campaign file and, with ``written=True``, the
copies that a finished campaign leaves in ``manifest.json`` and ``summary.json`` (which also carry
a ``description``, and may use the short form ``periapsis_min_km`` / ``success_rate``).

What a bound may name is the result vocabulary of :func:`requirement_columns`: the summary
columns of the vehicle, and the columns its runs' flight function adds. A launcher's campaign
flown with ``bellerophon montecarlo --margins`` adds the TVC-loop margin columns
(:data:`bellerophon.linear.slices.MARGIN_COLUMN_NAMES`), so its requirement may bound them, and
``vehicle_margins = true`` bounds them by the vehicle's own ``[margins]`` limits
(:func:`bellerophon.linear.slices.margin_bounds`; a bound the table gives itself wins)::

    [requirement]
    vehicle_margins = true            # min_phase_margin_deg >= margins.phase_margin_min_deg, ...
    [requirement.min]
    min_phase_margin_deg = 30.0
"""
from __future__ import annotations

import difflib
from dataclasses import dataclass, field

from bellerophon.errors import InputError
from bellerophon.checks import number, unknown

#: flight statuses a requirement may name
FLIGHT_STATUSES = ("orbit", "suborbital", "escape", "impact", "loss_of_control", "non_finite", "completed")
#: the statuses that count as a success when a requirement names none: a launcher's and an aircraft's
DEFAULT_STATUSES = {"launcher": ("orbit",), "aircraft": ("completed",)}
KEYS = {"success_ratio", "confidence_ratio", "statuses", "min", "max", "vehicle_margins"}
#: further keys of a requirement as written into results (manifest.json, summary.json)
WRITTEN_KEYS = {"description", "periapsis_min_km", "success_rate"}


@dataclass(frozen=True)
class Requirement:
    """What a successful run is, and how often it must succeed.

    A run succeeds when its status is one of ``statuses`` and every bound holds (a NaN value fails).
    """

    success_ratio: float = 0.9986
    confidence_ratio: float = 0.90
    statuses: tuple = ("orbit",)
    minimum: dict = field(default_factory=dict)
    maximum: dict = field(default_factory=dict)

    def describe(self):
        parts = ["status " + " | ".join(self.statuses)]
        parts += [f"{k} >= {v:g}" for k, v in self.minimum.items()]
        parts += [f"{k} <= {v:g}" for k, v in self.maximum.items()]
        return ", ".join(parts)

    def written(self):
        """The form written into summary.json and manifest.json (read back by the report)."""
        return {"description": self.describe(), "statuses": list(self.statuses), "min": dict(self.minimum),
                "max": dict(self.maximum), "success_ratio": self.success_ratio,
                "confidence_ratio": self.confidence_ratio}

    def evaluate(self, runs):
        """(success, failure_mode) Series for a runs table; failure_mode is '' for a success.

        The failure mode is the flight's status when that status cannot succeed, otherwise the
        first bound violated, written as e.g. ``periapsis_alt_km<300``.
        """
        import numpy as np
        import pandas as pd

        status = runs["status"].astype(str)
        ok_status = status.isin(list(self.statuses)).to_numpy()
        mode = np.where(ok_status, "", status.to_numpy(dtype=object)).astype(object)
        for col, bound in self.minimum.items():
            v = runs[col].to_numpy(dtype=float)
            bad = ok_status & (mode == "") & ~(v >= bound)
            mode[bad] = f"{col}<{bound:g}"
        for col, bound in self.maximum.items():
            v = runs[col].to_numpy(dtype=float)
            bad = ok_status & (mode == "") & ~(v <= bound)
            mode[bad] = f"{col}>{bound:g}"
        failure = pd.Series(mode, index=runs.index, dtype=object).astype(str)
        return pd.Series(failure == "", index=runs.index, dtype=bool), failure


def _ratio(file, key, value):
    v = number(file, key, value, minimum=0.0, strict=True)
    if v >= 1.0:
        raise InputError(file, key, f"a probability in (0, 1), got {v!r}")
    return float(v)


def requirement_columns(n_stages, extra_columns=()):
    """The columns a requirement of a vehicle of ``n_stages`` stages (0: an aircraft) may bound:
    its numeric summary columns (:func:`bellerophon.flight.output.summary_columns`) and the
    ``extra_columns`` its runs' flight function adds (e.g. the margins of ``montecarlo --margins``)."""
    from bellerophon.flight.output import summary_columns

    return [c.name for c in summary_columns(n_stages) if c.name not in ("status", "reason")] + list(extra_columns)


def _unknown_column(file, key, col, numeric, margins):
    """The InputError for a bound on a column the runs will not have."""
    if col in margins:
        return InputError(file, key, "a summary column of the runs table; this TVC-loop margin column is one only "
                                     "when the campaign runs with --margins (bellerophon montecarlo --margins)")
    near = difflib.get_close_matches(col, list(numeric) + list(margins), n=1)
    hint = f" (did you mean {near[0]!r}?)" if near else ""
    return InputError(file, key, "a summary column of the runs table" + hint)


def parse_requirement(file, table, n_stages=None, where="requirement", written=False, extra_columns=(),
                      margin_limits=None):
    """A validated :class:`Requirement` from a ``[requirement]`` table.

    Parameters
    ----------
    file : str or Path or None
        Named in the errors.
    table : dict
        The table; missing keys take the defaults of :class:`Requirement`.
    n_stages : int, optional
        Stage count of the vehicle (0: an aircraft): the bounds must name its summary columns or
        ``extra_columns`` (:func:`requirement_columns`), and an aircraft's default status is
        ``completed``; None: not checked.
    where : str
        Dotted prefix of the keys in the errors.
    written : bool
        Also accept the keys of a requirement written into results (:data:`WRITTEN_KEYS`), and
        bounds on the margin columns (checked when that campaign was loaded).
    extra_columns : sequence of str
        The columns the runs' flight function adds (its ``extra_columns``).
    margin_limits : dict, optional
        The vehicle's ``[margins]`` table, which ``vehicle_margins = true`` turns into bounds.

    Raises
    ------
    InputError
        Naming ``file`` and the key, for an unknown key or a bad value.
    """
    if not isinstance(table, dict):
        raise InputError(file, where, "a table [requirement]")
    unknown(file, where + ".", table, KEYS | WRITTEN_KEYS if written else KEYS)
    kw = {}
    for key in ("success_ratio", "confidence_ratio"):
        if key in table:
            kw[key] = _ratio(file, f"{where}.{key}", table[key])
    if written and "success_rate" in table and "success_ratio" not in table:
        kw["success_ratio"] = _ratio(file, f"{where}.success_rate", table["success_rate"])
    if "statuses" in table:
        st = table["statuses"]
        if not isinstance(st, list) or not st or any(s not in FLIGHT_STATUSES for s in st):
            raise InputError(file, f"{where}.statuses", "a non-empty list of flight statuses from "
                             + ", ".join(FLIGHT_STATUSES))
        kw["statuses"] = tuple(st)
    elif n_stages == 0:
        kw["statuses"] = DEFAULT_STATUSES["aircraft"]
    numeric = None if n_stages is None else requirement_columns(n_stages, extra_columns)
    vehicle_margins = table.get("vehicle_margins", False)
    if not isinstance(vehicle_margins, bool):
        raise InputError(file, f"{where}.vehicle_margins", f"true or false, got {vehicle_margins!r}")
    for side, attr in (("min", "minimum"), ("max", "maximum")):
        bounds = table.get(side, {})
        if not isinstance(bounds, dict):
            raise InputError(file, f"{where}.{side}", "a table of summary column = bound")
        for col, v in bounds.items():
            if numeric is not None and col not in numeric:
                from bellerophon.linear.slices import MARGIN_COLUMN_NAMES
                if not (written and col in MARGIN_COLUMN_NAMES):
                    raise _unknown_column(file, f"{where}.{side}.{col}", col, numeric, MARGIN_COLUMN_NAMES)
            number(file, f"{where}.{side}.{col}", v)
        kw[attr] = {k: float(v) for k, v in bounds.items()}
    if vehicle_margins:
        kw.update(_with_vehicle_margins(file, f"{where}.vehicle_margins", kw, numeric, margin_limits))
    if written and "periapsis_min_km" in table:
        v = float(number(file, f"{where}.periapsis_min_km", table["periapsis_min_km"]))
        kw["minimum"].setdefault("periapsis_alt_km", v)
    return Requirement(**kw)


def _with_vehicle_margins(file, key, kw, numeric, limits):
    """{"minimum": ..., "maximum": ...}: the bounds in ``kw`` with the vehicle's [margins] limits
    added on the margin columns (a bound already given stays)."""
    from bellerophon.linear.slices import MARGIN_COLUMN_NAMES, margin_bounds

    if numeric is not None and not set(MARGIN_COLUMN_NAMES) <= set(numeric):
        raise InputError(file, key, "false unless the campaign runs with --margins (bellerophon montecarlo "
                                    "--margins): without it the runs have no margin columns")
    if not limits:
        raise InputError(file, key, "false for a vehicle without a [margins] table of limits")
    low, high = margin_bounds(limits)
    return {"minimum": {**low, **kw.get("minimum", {})}, "maximum": {**high, **kw.get("maximum", {})}}
