"""The slice loop that every flight runs, launcher phase or aircraft flight alike.

A compiled flight loop (:func:`bellerophon.core.integrate.fly_phase`,
:func:`bellerophon.core.aircraft.fly_aircraft`) flies at most :data:`SLICE_STEPS` RK4 steps per
call and returns. Between calls, Python delivers Ctrl-C, the wall-clock budget is checked
(:class:`~bellerophon.errors.FlightTimeout`) and a full history log grows, up to
:data:`~bellerophon.flight.history.MAX_HISTORY_ROWS` rows: those three rules live here only.
"""
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from bellerophon import signals
from bellerophon.core.state import LOG_FULL, SLICE_END
from bellerophon.errors import FlightTimeout, InputError
from bellerophon.flight.history import MAX_HISTORY_ROWS

if TYPE_CHECKING:
    import pandas

SLICE_STEPS = 4000
"""RK4 steps per call of the compiled loop (a few milliseconds)."""
LOG_BLOCK = 4096
"""Rows a history log starts with at most; it doubles when full."""
SPARE_ROWS = 64
"""Rows beyond duration / history_dt a log starts with (event rows, the final row)."""


@dataclass
class FlightResult:
    """Summary (output columns of :mod:`bellerophon.flight.output`) and, when asked for, the
    history table."""
    summary: dict
    history: "pandas.DataFrame | None"      # pandas is imported for a history only: worker processes need none


class HistoryLog:
    """The rows a flight has logged (``rows[:n]``, SI, the compiled log layout)."""

    def __init__(self, duration, history_dt, n_columns):
        count = min(int(duration / history_dt) + SPARE_ROWS, LOG_BLOCK) if history_dt else 1
        self.rows = np.full((count, n_columns), np.nan)
        self.n = 0

    def grow(self):
        """Double the log (to :data:`MAX_HISTORY_ROWS` at most); InputError once it is that long."""
        if len(self.rows) >= MAX_HISTORY_ROWS:
            raise InputError(None, "history", f"more than {MAX_HISTORY_ROWS:,} rows; use a larger --history-dt")
        bigger = np.full((min(2 * len(self.rows), MAX_HISTORY_ROWS), self.rows.shape[1]), np.nan)
        bigger[:self.n] = self.rows[:self.n]
        self.rows = bigger

    def make_room(self):
        """Make sure one more row fits (before a row is written from Python)."""
        if self.n >= len(self.rows):
            self.grow()

    def filled(self):
        return self.rows[:self.n]


class WallClock:
    """A flight's wall-time budget (``budget_s`` None: no limit)."""

    def __init__(self, budget_s):
        self.budget_s = budget_s
        self.started = time.perf_counter()

    def check(self):
        if self.budget_s is not None:
            spent = time.perf_counter() - self.started
            if spent > self.budget_s:
                raise FlightTimeout(self.budget_s, spent)


def fly_slices(kernel, x, u, stats, log, t0, phase, model, core, clock):
    """Fly ``kernel(x, u, stats, log_rows, n_logged, t0, tick, SLICE_STEPS, phase, model, core)``
    slice by slice until it returns a status other than "slice ended" or "log full"; returns
    (t, status). ``x``, ``u``, ``stats`` and ``log`` are updated in place."""
    tick = 0
    while True:
        t, status, log.n, tick = kernel(x, u, stats, log.rows, log.n, t0, tick, SLICE_STEPS, phase, model, core)
        signals.check()                     # an interruption a destructor swallowed
        if status == LOG_FULL:
            log.grow()
        elif status != SLICE_END:
            return t, status
        clock.check()
