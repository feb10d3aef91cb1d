"""Percentile bands across runs in time (the trajectory fans), from a long-format history."""
import warnings

import numpy as np
import pandas as pd


QUOTED_PERCENTILES = (1.0, 50.0, 99.0)
"""Percentiles [%] quoted for every campaign output and drawn on its histogram."""


def percentile_band(history, values, percentiles=QUOTED_PERCENTILES):
    """Percentiles across runs of one quantity vs time, from a long-format history.

    Each run's samples are linearly interpolated onto one time grid (runs are sampled at the
    same interval but restart their sampling at their own event times, so raw sample times
    differ between runs); a run counts at a grid time only within its own first and last
    sample.

    Parameters
    ----------
    history : pandas.DataFrame
        Long format: ``run_id``, ``t_s`` [s] and quantities, sorted by time within each run.
    values : pandas.Series
        The quantity, aligned with ``history`` (e.g. ``history.alt_m / 1e3``).
    percentiles : sequence of float
        Which percentiles [%].

    Returns
    -------
    pandas.DataFrame
        Index ``t_s`` [s]: from the earliest sample to the latest, at the median sample
        interval; a column ``p<k>`` per percentile (the quantity's unit) and ``n``, the runs
        flying at that time. Empty (no rows) when ``history`` is.
    """
    if len(history) == 0:                # no run logged a sample: an empty band
        band = pd.DataFrame({f"p{p:g}": [] for p in percentiles}, index=pd.Index([], name="t_s"), dtype=float)
        band["n"] = np.zeros(0, dtype=int)
        return band
    t = history["t_s"].to_numpy(dtype=float)
    v = values.to_numpy(dtype=float)
    runs = history.groupby("run_id", sort=True).indices
    steps = np.concatenate([np.diff(t[i]) for i in runs.values()])
    dt = float(np.median(steps[steps > 0])) if np.any(steps > 0) else 1.0
    grid = t.min() + dt * np.arange(int(round((t.max() - t.min()) / dt)) + 1)
    samples = np.full((len(runs), grid.size), np.nan)
    for row, i in enumerate(runs.values()):
        inside = (grid >= t[i][0] - 1e-9 * dt) & (grid <= t[i][-1] + 1e-9 * dt)
        samples[row, inside] = np.interp(grid[inside], t[i], v[i])
    n = np.sum(~np.isnan(samples), axis=0)
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)      # all-NaN columns: no run flying
        pct = np.nanpercentile(samples, percentiles, axis=0)
    band = pd.DataFrame({f"p{p:g}": row for p, row in zip(percentiles, pct)},
                        index=pd.Index(grid, name="t_s"))
    band["n"] = n
    return band
