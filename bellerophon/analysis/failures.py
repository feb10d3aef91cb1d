"""The runs that went wrong: the worst runs by one output, and the failures grouped by mode."""
import pandas as pd

from bellerophon.results.stats import failure_counts


def worst_runs(runs, column="periapsis_alt_km", n=10):
    """The n runs with the lowest value of a column.

    Runs with no value (NaN: the flight errored or went non-finite before insertion) come
    first, since they are the least understood; ties keep run-id order.

    Parameters
    ----------
    runs : pandas.DataFrame
        One row per run, with ``run_id``.
    column : str
        Column to rank by.
    n : int
        How many.

    Returns
    -------
    pandas.DataFrame
        Those rows, worst first.
    """
    ranked = runs.sort_values("run_id", kind="stable")
    ranked = ranked.sort_values(column, na_position="first", kind="stable")
    return ranked.head(n)


def failure_modes(runs):
    """The runs that missed the requirement, by failure mode.

    Parameters
    ----------
    runs : pandas.DataFrame
        One row per run, with ``run_id``, ``reason`` and ``failure_mode`` ('' for a success;
        else the flight status or the bound violated, as ``Requirement.evaluate`` writes it).

    Returns
    -------
    pandas.DataFrame
        Index: failure mode, most frequent first; columns ``count``, ``fraction`` (of all
        runs, [-]), ``reason`` (the most frequent reason) and ``run_ids`` (up to 5, lowest
        first).
    """
    counts = failure_counts(runs["failure_mode"])
    groups = runs[runs["failure_mode"] != ""].groupby("failure_mode")
    return pd.DataFrame({
        "count": pd.Series(counts, dtype=int),
        "fraction": pd.Series(counts, dtype=float) / len(runs),
        "reason": groups["reason"].agg(lambda r: r.mode().iloc[0]),
        "run_ids": groups["run_id"].agg(lambda ids: sorted(ids.tolist())[:5]),
    }).loc[list(counts)]
