"""Campaign statistics: success probability against a requirement, and output distributions.

* success rate with the exact (Clopper–Pearson) binomial interval,
  ``[B(a/2; k, n-k+1), B(1-a/2; k+1, n-k)]`` with ``B`` the beta quantile;
* whether the requirement ``p`` is demonstrated at confidence ``c``: the one-sided lower
  Clopper–Pearson bound ``B(1-c; k, n-k+1) >= p``;
* runs needed to demonstrate ``p`` at confidence ``c`` with zero failures,
  ``N = ceil(ln(1-c) / ln(p))`` (p = 0.9986, c = 0.9 gives 1644; docs/model.md §12.1), and with
  ``f`` failures the smallest N with ``P(X <= f | N, 1-p) <= 1-c``;
* mean, σ (ddof 1), min, max and percentiles (linear interpolation, numpy's default) of the
  finite values of each output;
* failure counts by mode.

Success and failure counts are over the dispersed runs (run_id >= 1); the output statistics over
the dispersed runs in orbit (status ``orbit``), as in the report: the "periapsis" of an impact,
thousands of km below the surface, would swamp them (failures are counted by mode instead).
Run 0, the nominal, is reported apart.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import special   # not scipy.stats: its import alone takes 0.75 s of every campaign

from bellerophon.tables import jsonable

#: percentiles reported for every output [%]; 1/50/99 plus the ±3σ-equivalent tails of §12.1
PERCENTILES = (0.135, 1.0, 2.275, 50.0, 97.725, 99.0, 99.865)
#: outputs whose statistics the CLI prints (all numeric outputs go into summary.json)
HEADLINE = ("periapsis_alt_km", "apoapsis_alt_km", "eccentricity", "inclination_deg")
#: the same for an aircraft: altitude, airspeed, load factor and angle of attack
AIRCRAFT_HEADLINE = ("alt_change_m", "min_airspeed_m_per_s", "max_load_factor_ratio", "max_alpha_deg")


def clopper_pearson(successes, trials, confidence=0.95):
    """Two-sided exact binomial interval (lo, hi) for the success probability."""
    k, n = int(successes), int(trials)
    if n <= 0:
        return (math.nan, math.nan)
    a = 1.0 - confidence
    lo = 0.0 if k == 0 else float(special.betaincinv(k, n - k + 1, a / 2))
    hi = 1.0 if k == n else float(special.betaincinv(k + 1, n - k, 1 - a / 2))
    return lo, hi


def lower_bound(successes, trials, confidence=0.90):
    """One-sided exact (Clopper–Pearson) lower confidence bound of the success probability."""
    k, n = int(successes), int(trials)
    if n <= 0:
        return math.nan
    return 0.0 if k == 0 else float(special.betaincinv(k, n - k + 1, 1.0 - confidence))


def runs_needed(p, confidence=0.90, failures=0):
    """Smallest number of runs that demonstrates success probability ``p`` at ``confidence``
    when ``failures`` of them fail (0: ``ceil(ln(1-c)/ln(p))``)."""
    if not 0 < p < 1:
        raise ValueError("p must lie in (0, 1)")
    if failures == 0:
        n = math.log(1.0 - confidence) / math.log(p)
        return int(math.ceil(n - 1e-9))    # 1e-9: no extra run when the quotient is an integer
    def enough(n):     # P(at most `failures` failures in n runs | p) small enough
        return special.bdtr(failures, n, 1.0 - p) <= 1.0 - confidence

    lo = max(failures + 1, runs_needed(p, confidence, 0)) - 1     # not enough (or too few runs)
    hi = lo + 1
    while not enough(hi):            # the cdf falls with n: bracket, then bisect
        lo, hi = hi, 2 * hi
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if enough(mid) else (mid, hi)
    return hi


def describe(values, percentiles=PERCENTILES):
    """Mean, σ, min, max and percentiles of the finite values (NaN/inf ignored, counted)."""
    v = np.asarray(values, dtype=float)
    finite = v[np.isfinite(v)]
    out = {"count": int(finite.size), "non_finite": int(v.size - finite.size)}
    if finite.size == 0:
        out.update(mean=None, std=None, min=None, max=None)
        out["percentiles"] = {f"{q:g}": None for q in percentiles}
        return out
    out["mean"] = float(finite.mean())
    out["std"] = float(finite.std(ddof=1)) if finite.size > 1 else None
    out["min"] = float(finite.min())
    out["max"] = float(finite.max())
    out["percentiles"] = {f"{q:g}": float(x) for q, x in zip(percentiles, np.percentile(finite, percentiles))}
    return out


def failure_counts(failure_mode):
    """{mode: count} for the non-empty failure modes, most frequent first."""
    modes = [m for m in failure_mode if m]
    counts = {}
    for m in modes:
        counts[m] = counts.get(m, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))


def success_statistics(successes, trials, required=0.9986, confidence=0.90):
    """The success block of summary.json."""
    lo, hi = clopper_pearson(successes, trials, 0.95)
    lower = lower_bound(successes, trials, confidence)
    failures = trials - successes
    return {
        "successes": int(successes),
        "runs": int(trials),
        "rate": successes / trials if trials else None,
        "ci95_clopper_pearson": [lo, hi] if trials else None,
        "required_rate": required,
        "confidence": confidence,
        "lower_bound_at_confidence": lower if trials else None,
        "demonstrated": bool(trials and lower >= required),
        "runs_needed_zero_failures": runs_needed(required, confidence, 0),
        "runs_needed_if_no_further_failures": runs_needed(required, confidence, failures) if trials else None,
    }


def summarize(runs, campaign, elapsed_s=None):
    """summary.json for a runs table (columns as written by montecarlo)."""
    from bellerophon.flight.output import normal_end_status, summary_columns

    dispersed = runs[runs["run_id"] != 0]
    req = campaign.requirement
    out = {
        "campaign": campaign.name,
        "seed": campaign.seed,
        "runs_in_campaign": campaign.runs,
        "runs_in_table": int(len(runs)),
        "dispersed_runs": int(len(dispersed)),
        "sampling": campaign.sampling,
        "requirement": req.written(),
        "success": success_statistics(int(dispersed["success"].sum()), int(len(dispersed)),
                                      req.success_ratio, req.confidence_ratio),
        "status_counts": {k: int(v) for k, v in dispersed["status"].value_counts().sort_index().items()},
        "failures": failure_counts(dispersed["failure_mode"]),
    }
    if elapsed_s is not None:
        out["elapsed_s"] = elapsed_s
    numeric = [c.name for c in summary_columns(campaign.vehicle.n_stages) if c.name not in ("status", "reason")]
    status = normal_end_status(campaign.vehicle.n_stages)
    ended = dispersed[dispersed["status"] == status]
    out["statistics_population"] = f"the {len(ended)} dispersed runs with status {status}"
    out["statistics"] = {c: describe(ended[c]) for c in numeric if c in ended}
    nominal = runs[runs["run_id"] == 0]
    if len(nominal):
        row = nominal.iloc[0]
        out["nominal"] = {"status": str(row["status"]), "reason": str(row["reason"]),
                          "success": bool(row["success"]),
                          **{c: jsonable(float(row[c])) for c in numeric if c in nominal}}
    return out


def format_summary(summary):
    """The text the CLI prints at the end of a campaign."""
    s = summary["success"]
    lines = [f"campaign {summary['campaign']}: {summary['runs_in_table']} runs in the table "
             f"({summary['dispersed_runs']} dispersed"
             + (" + the nominal run 0" if "nominal" in summary else "") + f"), seed {summary['seed']}"
             + (f", {summary['elapsed_s']:.1f} s" if summary.get("elapsed_s") is not None else "")]
    lines.append(f"requirement: {summary['requirement']['description']}; "
                 f"success >= {100 * s['required_rate']:.4g} % at {100 * s['confidence']:.0f} % confidence")
    if s["runs"]:
        lo, hi = s["ci95_clopper_pearson"]
        verdict = "demonstrated" if s["demonstrated"] else "not demonstrated"
        lines.append(f"success: {s['successes']}/{s['runs']} = {100 * s['rate']:.2f} % "
                     f"(95 % CI {100 * lo:.2f} - {100 * hi:.2f} %, Clopper-Pearson); {verdict} at "
                     f"{100 * s['confidence']:.0f} % confidence (lower bound {100 * s['lower_bound_at_confidence']:.2f} %)")
    lines.append(f"runs needed to demonstrate {100 * s['required_rate']:.4g} % at {100 * s['confidence']:.0f} % "
                 f"confidence: {s['runs_needed_zero_failures']} with zero failures"
                 + (f"; with the {s['runs'] - s['successes']} failures seen, "
                    f"{s['runs_needed_if_no_further_failures']} runs in all if no further run fails"
                    if s.get("runs_needed_if_no_further_failures") and s["successes"] < s["runs"] else ""))
    stats = summary.get("statistics", {})
    launcher = "periapsis_alt_km" in stats
    rows = [c for c in (HEADLINE if launcher else AIRCRAFT_HEADLINE) if c in stats]
    if rows and s["runs"]:
        what = "orbit results" if launcher else "results"
        lines.append(f"{what} over {summary.get('statistics_population', 'the dispersed runs')}:")
        head = f"{'':24s}{'mean':>11s}{'sigma':>11s}{'min':>11s}{'p1':>11s}{'p50':>11s}{'p99':>11s}{'n':>7s}"
        lines.append(head)
        for c in rows:
            d = stats[c]
            vals = [d["mean"], d["std"], d["min"], d["percentiles"]["1"], d["percentiles"]["50"],
                    d["percentiles"]["99"]]
            lines.append(f"{c:24s}" + "".join(f"{_fmt(v):>11s}" for v in vals) + f"{d['count']:7d}")
    failures = summary.get("failures", {})
    lines.append("failures by mode: " + (", ".join(f"{k} {v}" for k, v in failures.items()) if failures else "none"))
    nom = summary.get("nominal")
    if nom:
        if "periapsis_alt_km" in nom:
            shown = (f"periapsis {_fmt(nom.get('periapsis_alt_km'))} km, "
                     f"apoapsis {_fmt(nom.get('apoapsis_alt_km'))} km")
        else:
            shown = ", ".join(f"{c} {_fmt(nom.get(c))}" for c in AIRCRAFT_HEADLINE if c in nom)
        lines.append(f"nominal (run 0): {nom['status']}, {shown}"
                     + ("" if nom["success"] else f" (fails the requirement: {nom['reason']})"))
    return "\n".join(lines)


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    a = abs(v)
    if a != 0 and (a < 1e-3 or a >= 1e6):
        return f"{v:.4g}"
    return f"{v:.4f}" if a < 1 else f"{v:.2f}"
