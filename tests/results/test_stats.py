"""Campaign statistics against scipy/numpy on known samples."""
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from bellerophon.montecarlo import load_campaign
from bellerophon.results.stats import (clopper_pearson, describe, failure_counts, format_summary, lower_bound,
                               runs_needed, summarize)

REPO = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("k,n", [(0, 10), (10, 10), (997, 999), (1, 1), (50, 100), (9990, 10000)])
def test_clopper_pearson_matches_scipy_exact_interval(k, n):
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="exact")
    lo, hi = clopper_pearson(k, n, 0.95)
    assert lo == pytest.approx(ci.low, abs=1e-12)
    assert hi == pytest.approx(ci.high, abs=1e-12)


@pytest.mark.parametrize("k,n", [(1644, 1644), (990, 1000), (3, 7)])
def test_one_sided_lower_bound_matches_scipy(k, n):
    ci = stats.binomtest(k, n, alternative="greater").proportion_ci(confidence_level=0.90, method="exact")
    assert lower_bound(k, n, 0.90) == pytest.approx(ci.low, abs=1e-12)


def test_runs_needed_zero_failures():
    assert runs_needed(0.9986, 0.90) == 1644           # docs/model.md §12.1
    assert runs_needed(0.99, 0.95) == 299
    for p, c in ((0.9986, 0.9), (0.999, 0.99), (0.9, 0.5)):
        n = runs_needed(p, c)
        assert n >= math.log(1 - c) / math.log(p) > n - 1
        # the zero-failure demonstration: p**N <= 1 - c, equivalently the lower CP bound reaches p
        assert lower_bound(n, n, c) >= p > lower_bound(n - 1, n - 1, c)


@pytest.mark.parametrize("failures", [1, 2, 10])
def test_runs_needed_with_failures_is_the_smallest_sufficient_n(failures):
    p, c = 0.9986, 0.90
    n = runs_needed(p, c, failures)
    assert stats.binom.cdf(failures, n, 1 - p) <= 1 - c < stats.binom.cdf(failures, n - 1, 1 - p)
    assert lower_bound(n - failures, n, c) >= p - 1e-9


def test_describe_matches_numpy_and_scipy():
    rng = np.random.default_rng(3)
    x = rng.normal(700.0, 80.0, 999)
    d = describe(np.concatenate([x, [np.nan, np.inf]]))
    ref = stats.describe(x)
    assert d["count"] == 999 and d["non_finite"] == 2
    assert d["mean"] == pytest.approx(ref.mean, rel=1e-13)
    assert d["std"] == pytest.approx(math.sqrt(ref.variance), rel=1e-12)
    assert (d["min"], d["max"]) == (ref.minmax[0], ref.minmax[1])
    for q in ("0.135", "1", "2.275", "50", "97.725", "99", "99.865"):
        assert d["percentiles"][q] == pytest.approx(np.percentile(x, float(q)), rel=1e-13)
    assert d["percentiles"]["50"] == pytest.approx(np.median(x))
    assert describe([np.nan])["mean"] is None


def test_failure_counts():
    assert failure_counts(["", "suborbital", "error", "", "suborbital"]) == {"suborbital": 2, "error": 1}
    assert failure_counts(["", ""]) == {}


def test_summary_of_a_known_table():
    c = load_campaign(REPO / "tests" / "data" / "small.toml")
    n = 21
    rng = np.random.default_rng(0)
    table = pd.DataFrame({"run_id": np.arange(n), "status": ["orbit"] * 19 + ["suborbital", "error"],
                          "reason": [""] * n})
    from bellerophon.flight.output import summary_columns
    for col in summary_columns(3):
        if col.name not in ("status", "reason"):
            table[col.name] = rng.normal(500, 50, n)
    table.loc[20, "periapsis_alt_km"] = np.nan
    ok, mode = c.requirement.evaluate(table)
    table.insert(3, "success", ok)
    table.insert(4, "failure_mode", mode)
    s = summarize(table, c)
    assert s["dispersed_runs"] == 20
    assert s["success"]["successes"] == int(ok.iloc[1:].sum())
    lo, hi = s["success"]["ci95_clopper_pearson"]
    ref = stats.binomtest(s["success"]["successes"], 20).proportion_ci(method="exact")
    assert (lo, hi) == (pytest.approx(ref.low), pytest.approx(ref.high))
    assert s["success"]["runs_needed_zero_failures"] == 1644
    # output statistics over the dispersed runs in orbit: runs 1..18 (19 is suborbital, 20 an error)
    assert s["statistics"]["periapsis_alt_km"]["count"] == 18
    assert s["statistics"]["periapsis_alt_km"]["mean"] == pytest.approx(table["periapsis_alt_km"].iloc[1:19].mean())
    assert s["failures"]["suborbital"] == 1 and s["failures"]["error"] == 1
    assert s["nominal"]["status"] == "orbit"
    text = format_summary(s)
    for word in ("success:", "95 % CI", "1644", "periapsis_alt_km", "apoapsis_alt_km", "eccentricity",
                 "inclination_deg", "failures by mode", "nominal (run 0)"):
        assert word in text
