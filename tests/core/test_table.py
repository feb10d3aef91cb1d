"""Piecewise-linear tables as windows into one pool (core/table.py) against ``numpy.interp``.

Reference: ``numpy.interp`` (linear, clamped at both ends) and, for the slope, the difference
quotient of the segment that ``numpy.searchsorted`` finds. Tables of 2, 7 and 1000 rows with
random, strictly increasing abscissae and three columns share one float64 pool, so a wrong
start offset or column stride reads a neighbour's numbers. Tolerances: 1e-14 relative to the
column's largest value (interpolation is one subtraction, one division and one fused step:
a few ulp); the nodes and the lower clamp are exact, the last node and the upper clamp are
y_n−2 + 1·(y_n−1 − y_n−2), within an ulp of y_n−1.

Every table has the same numba type (two integers), whatever its length: the kernels compile
once. A table used to be a tuple per column, so a 1000-row aero table was a new type for every
kernel and a recompile of the flight loop that took more than 400 s.
"""
import numba
import numpy as np
import pytest

from bellerophon.core import table
from bellerophon.core.aero import aero_force_torque_b
from bellerophon.core.integrate import fly_phase
from bellerophon.core.log import N_LOG
from bellerophon.core.state import N_CMD, N_STATS, POWERED, SLICE_END
from bellerophon.core.table import Table, interp, slope, weight
from bellerophon.params.types import Phase

LENGTHS = (2, 7, 1000)
N_COLS = 3          # abscissa + two value columns
COMPILED = not numba.config.DISABLE_JIT


def _pool(rng):
    """One pool holding a table of every length (after a few unrelated values), and the tables
    as (Table, abscissa, [value columns]) built independently of core/table.py."""
    parts = [rng.normal(size=5)]           # the first table does not start at 0
    size = 5
    tables = []
    for n in LENGTHS:
        x = np.cumsum(rng.uniform(0.1, 2.0, size=n)) - rng.uniform(0.0, 50.0)
        cols = [rng.normal(scale=10.0 ** k, size=n) for k in range(N_COLS - 1)]
        tables.append((Table(size, n), x, cols))
        parts += [x, *cols]
        size += n * N_COLS
    return np.concatenate(parts), tables


def _queries(x, rng):
    """Inside, at every node (≤ 50 of them), on both sides of the table, and far outside."""
    span = x[-1] - x[0]
    nodes = x if len(x) <= 50 else x[rng.choice(len(x), 50, replace=False)]
    return np.concatenate([rng.uniform(x[0], x[-1], 200), nodes, [x[0] - 1e-3, x[-1] + 1e-3, x[0] - 10 * span,
                                                                 x[-1] + 10 * span]])


@pytest.fixture(scope="module")
def pool():
    return _pool(np.random.default_rng(20260301))


def test_interp_matches_numpy(pool):
    data, tables = pool
    rng = np.random.default_rng(7)
    for tab, x, cols in tables:
        for c, y in enumerate(cols, start=1):
            scale = np.max(np.abs(y))
            for q in _queries(x, rng):
                assert abs(interp(q, data, tab, c) - np.interp(q, x, y)) <= 1e-14 * scale, (tab.n, c, q)
            # clamped ends and nodes: the table values, exactly below the table and at the nodes
            # below the last; at and above the last node y_n−2 + 1·(y_n−1 − y_n−2), within an ulp
            assert interp(x[0] - 5.0, data, tab, c) == y[0]
            last_ulp = 2.0 * np.finfo(float).eps * max(abs(y[-1]), abs(y[-2]))
            for q in (x[-1], x[-1] + 5.0):
                assert abs(interp(q, data, tab, c) - y[-1]) <= last_ulp
            for i in range(0, tab.n - 1, max(1, tab.n // 7)):
                assert interp(x[i], data, tab, c) == y[i]
        # column 0 is the abscissa itself: interpolating it is the identity inside the table
        q = rng.uniform(x[0], x[-1], 50)
        np.testing.assert_allclose([interp(v, data, tab, 0) for v in q], q, rtol=1e-15, atol=1e-13)


def test_weight_serves_every_column(pool):
    """(lo, w) of ``weight``: x_lo <= q < x_lo+1 and q = x_lo + w (x_lo+1 − x_lo), w in [0, 1];
    clamped: (0, 0) below, (n − 2, 1) above; ``column`` at (lo, w) equals ``interp``."""
    data, tables = pool
    rng = np.random.default_rng(8)
    for tab, x, cols in tables:
        for q in _queries(x, rng):
            lo, w = weight(q, data, tab)
            assert 0 <= lo <= tab.n - 2 and 0.0 <= w <= 1.0
            if q <= x[0]:
                assert (lo, w) == (0, 0.0)
            elif q >= x[-1]:
                assert (lo, w) == (tab.n - 2, 1.0)
            else:
                assert lo == np.searchsorted(x, q, side="right") - 1
                assert x[lo] + w * (x[lo + 1] - x[lo]) == pytest.approx(q, rel=1e-15, abs=1e-13)
            for c in range(1, N_COLS):
                assert table.column(data, tab, c, lo, w) == interp(q, data, tab, c)


def test_slope_is_the_segment_difference_quotient(pool):
    """d(column)/dx on the active segment, 0 outside [x_0, x_n−1); checked against the segment
    found by searchsorted and, inside segments, against a central difference of numpy.interp."""
    data, tables = pool
    rng = np.random.default_rng(9)
    for tab, x, cols in tables:
        for c, y in enumerate(cols, start=1):
            for q in _queries(x, rng):
                s = slope(q, data, tab, c)
                if q < x[0] or q >= x[-1]:
                    assert s == 0.0
                    continue
                i = np.searchsorted(x, q, side="right") - 1
                ref = (y[i + 1] - y[i]) / (x[i + 1] - x[i])
                assert s == pytest.approx(ref, rel=1e-14, abs=1e-14 * np.max(np.abs(y)))
                h = 1e-6 * (x[i + 1] - x[i])
                if x[i] + h < q < x[i + 1] - h:
                    fd = (np.interp(q + h, x, y) - np.interp(q - h, x, y)) / (2 * h)
                    assert s == pytest.approx(fd, rel=1e-6, abs=1e-6 * abs(ref))


@pytest.mark.skipif(not COMPILED, reason="compiled specialisations exist only with the JIT")
def test_one_specialisation_for_every_length(pool):
    """interp, weight and slope are compiled once for a Table argument: calling them with a
    2-row and then a 1000-row table (and with a second pool) adds no signature."""
    data, tables = pool
    for fn in (interp, slope):
        fn(0.5, data, tables[0][0], 1)
    weight(0.5, data, tables[0][0])
    before = {fn: list(fn.signatures) for fn in (interp, weight, slope)}
    other = np.random.default_rng(3).normal(size=data.size + 17)
    for tab, x, _ in tables[1:]:
        for d in (data, other):
            interp(float(x[3 % tab.n]), d, tab, 2)
            slope(float(x[0]), d, tab, 1)
            weight(float(x[-1]), d, tab)
    for fn, sigs in before.items():
        assert list(fn.signatures) == sigs and len(sigs) == 1, fn


def _aero_pool(n, ideal):
    """An aero table of n rows (Mach 0..10) appended to the B1 pool, and stage 1 reading it."""
    core = ideal.flight.core
    mach = np.linspace(0.0, 10.0, n)
    at = ideal.column(core, ideal.flight.stages[0].aero.aero_table, 0)
    cols = [np.interp(mach, at, ideal.column(core, ideal.flight.stages[0].aero.aero_table, c)) for c in range(1, 5)]
    core, tab = ideal.add_table(core, mach, *cols)
    stage = ideal.flight.stages[0]
    return core, stage._replace(aero=stage.aero._replace(aero_table=tab))


@pytest.mark.skipif(not COMPILED, reason="compiled specialisations exist only with the JIT")
def test_long_aero_table_reuses_the_compiled_flight_loop(ideal):
    """The regression of the issue: a 2-row and a 1000-row aero table (resampled from B1's 12
    rows) in the aerodynamics kernel and in the whole flight loop compile nothing new. The
    1000-row table flies the first five ticks as B1's does, to 1e-9 relative: at the Mach
    numbers of these ticks (< 0.1, inside B1's first segment 0–0.6) the resampled table is
    the same linear function up to rounding, so the loop really read the new table's rows.
    (``aero_force_torque_b`` is a kernel-only kernel: this test's Python calls reach its
    Python-callable twin, see ``core/_jit.py``.)"""
    flight = ideal.flight
    phase = Phase(kind=POWERED, stage=1, t_ignition=0.0, t_end=1.0, tick=flight.tick_powered,
                  steps_per_tick=flight.steps_per_tick, apoapsis_lead=-1.0, log_every=1)
    runs = []
    for core, stage in [(flight.core, flight.stages[0]), _aero_pool(2, ideal), _aero_pool(1000, ideal)]:
        aero_force_torque_b((300.0, 5.0, -8.0), 0.02, 300.0, (0.0, 0.1, 0.0), (2.0, 0.0, 0.0), True,
                            stage.aero, core.data)
        x, u, stats, log = flight.x0.copy(), np.zeros(N_CMD), np.zeros(N_STATS), np.full((8, N_LOG), np.nan)
        status = fly_phase(x, u, stats, log, 0, 0.0, 0, 5, phase, stage, core)[1]
        assert status == SLICE_END
        runs.append(x)
        if len(runs) == 1:
            sigs = {fn: list(fn.signatures) for fn in (aero_force_torque_b.python_twin, fly_phase)}
    for fn, before in sigs.items():
        assert list(fn.signatures) == before and len(before) == 1, fn
    np.testing.assert_allclose(runs[2], runs[0], rtol=1e-9, atol=0.0)
