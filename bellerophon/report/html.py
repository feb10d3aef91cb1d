"""The report page: its CSS, the HTML pieces and one function per section.

Each quoted number is an element ``<span data-q="KEY" data-value="JSON">text</span>``, which lets
tests (and scripts) read the exact values back. Figures are embedded as base64 PNG, and the page
uses no external CSS or JavaScript, so it opens offline.
"""
import base64
import html
import json
import math
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bellerophon.analysis.bands import QUOTED_PERCENTILES
from bellerophon.analysis.dispersion import (contour_guidance, covariance_ellipses, empirical_regions,
                                             gaussian_coverage, sigma_probability)
from bellerophon.analysis.failures import failure_modes, worst_runs
from bellerophon.figures.campaign import FAN_QUANTITIES
from bellerophon.figures.common import is_constant, label
from bellerophon.figures.footprint import body_label
from bellerophon.flight import output as schema
from bellerophon.report.reader import margin_limits, rerun_command
from bellerophon.results import stats


INTERVAL_CONFIDENCE = 0.95
"""Two-sided confidence of the quoted success-rate interval [-]."""
WORST_RUNS = 10
"""Rows of the worst-runs table."""

class RunWords(NamedTuple):
    """How the report speaks of the runs that ended as planned, for one vehicle kind."""

    results: str          # heading of the statistics section
    ended: str            # those runs, e.g. "dispersed runs in orbit"
    reached: str          # what they did, e.g. "reached orbit"


RUN_WORDS = {
    "launcher": RunWords("Orbit results", "dispersed runs in orbit", "reached orbit"),
    "aircraft": RunWords("Flight results", "completed dispersed runs", "completed their flight"),
}
"""Vehicle kind -> the words for its runs (an aircraft's runs complete their flight, they reach no orbit)."""


def _words(results):
    return RUN_WORDS["aircraft" if results.is_aircraft else "launcher"]


def _q(key, value, text=None):
    """A quoted number: a span whose ``data-value`` is the exact value (JSON; NaN for None)
    and whose text shows it (6 significant digits, '—' for NaN, unless ``text`` is given)."""
    if isinstance(value, (int, np.integer, bool, np.bool_)):
        value, shown = int(value), str(int(value))
    else:
        value = float("nan") if value is None else float(value)
        shown = "—" if np.isnan(value) else f"{value:.6g}"
    return (f'<span data-q="{html.escape(key)}" data-value="{html.escape(json.dumps(value))}">'
            f"{html.escape(shown if text is None else text)}</span>")


def _pct(key, fraction):
    """A quoted fraction [-] shown in percent with three decimals."""
    return _q(key, fraction, f"{100.0 * fraction:.3f} %")


def _table(header, rows, cls=""):
    """An HTML table from a header and rows of already-escaped cell HTML."""
    head = "".join(f"<th>{h}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in row) + "</tr>" for row in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def _figure_html(path, caption):
    """A figure element embedding a PNG file as base64."""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return (f'<figure id="fig-{path.stem}"><img src="data:image/png;base64,{data}" '
            f'alt="{html.escape(caption)}"><figcaption>{html.escape(caption)}</figcaption></figure>')


_CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 80em; padding: 0 1em; color: #222; }
h1 { font-size: 1.6em; } h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; vertical-align: top; }
th { background: #f0f0f0; } td:first-child, th:first-child { text-align: left; }
.wide { display: block; overflow-x: auto; white-space: nowrap; }
code { font-size: 0.85em; background: #f6f6f6; padding: 0.1em 0.3em; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; }
figure img { max-width: 100%; } figcaption { font-size: 0.85em; color: #555; max-width: 50em; }
.pass { color: #070; font-weight: bold; } .fail { color: #b00; font-weight: bold; }
"""


def header_section(results):
    """The page's title and the run directory, campaign file and seed it reports on."""
    seed = "—" if results.seed is None else html.escape(str(results.seed))
    return (f"<h1>Monte Carlo report: {html.escape(results.name)}</h1>"
            f"<p>Run directory <code>{html.escape(str(results.run_dir))}</code>; campaign file "
            f"<code>{html.escape(results.campaign_file)}</code>; master seed {seed}.</p>")


def nominal_section(results):
    """One paragraph on run 0, the undispersed nominal; '' when the table has no run 0."""
    nominal = results.runs[results.runs["run_id"] == 0]
    if nominal.empty:
        return ""
    r = nominal.iloc[0]
    verdict = "meets the requirement" if r["success"] else f"misses the requirement ({html.escape(r['failure_mode'])})"
    if results.is_aircraft:
        shown = ", ".join(f"{html.escape(label(c))} {_q(f'nominal:{c}', r[c])}"
                          for c in ("alt_change_m", "min_load_factor_ratio", "max_load_factor_ratio") if c in r)
        return (f"<p>Run 0, the undispersed nominal: {html.escape(str(r['status']))}, {shown}; it {verdict}. "
                "Every statistic below is over the dispersed runs (run_id ≥ 1).</p>")
    return (f"<p>Run 0, the undispersed nominal: {html.escape(str(r['status']))}, periapsis "
            f"{_q('nominal:periapsis_alt_km', r['periapsis_alt_km'])} km, apoapsis "
            f"{_q('nominal:apoapsis_alt_km', r['apoapsis_alt_km'])} km; it {verdict}. "
            "Every statistic below is over the dispersed runs (run_id ≥ 1).</p>")


def success_section(results):
    """Requirement, success rate and its interval, runs needed; returns HTML."""
    req, runs = results.requirement, results.dispersed
    n, k = len(runs), int(runs["success"].sum())
    lo, hi = stats.clopper_pearson(k, n, INTERVAL_CONFIDENCE)
    lower = stats.lower_bound(k, n, req.confidence_ratio)
    verdict = ('<span class="pass">requirement demonstrated</span>' if lower >= req.success_ratio
               else '<span class="fail">requirement not demonstrated</span>')
    bounds = [f"{html.escape(col)} ≥ {_q(f'requirement:min:{col}', v)}" for col, v in req.minimum.items()]
    bounds += [f"{html.escape(col)} ≤ {_q(f'requirement:max:{col}', v)}" for col, v in req.maximum.items()]
    c_int, c_dem = f"{100 * INTERVAL_CONFIDENCE:g} %", f"{100 * req.confidence_ratio:g} %"
    rows = [
        ["a run succeeds when", "status " + html.escape(" | ".join(req.statuses))
         + "".join(", " + b for b in bounds) + f" (requirement from {html.escape(results.requirement_source)})"],
        ["required success probability p", _pct("requirement:success_ratio", req.success_ratio)],
        ["confidence c at which p must be demonstrated", _pct("requirement:confidence_ratio", req.confidence_ratio)],
        ["dispersed runs", _q("n_runs", n)],
        ["runs that met the requirement", _q("n_success", k)],
        ["success rate", _pct("success_rate", k / n)],
        [f"{c_int} confidence interval (Clopper–Pearson, two-sided)",
         "[" + _pct("success_ci_low", lo) + ", " + _pct("success_ci_high", hi) + "]"],
        [f"{c_dem} lower confidence bound (Clopper–Pearson, one-sided)",
         _pct("success_lower_bound", lower) + " " + verdict],
        [f"runs needed to demonstrate p at {c_dem} with zero failures (N ≥ ln(1 − c)/ln p)",
         _q("runs_needed", stats.runs_needed(req.success_ratio, req.confidence_ratio))],
    ]
    if k < n:
        rows.append([f"runs needed in all to demonstrate p at {c_dem} with the {n - k} failures seen, "
                     "if no further run fails",
                     _q("runs_needed_observed", stats.runs_needed(req.success_ratio, req.confidence_ratio, n - k))])
    return "<h2>Requirement and success</h2>" + _table(["", ""], rows, "kv")


def failure_section(results):
    """Failure modes table; returns HTML."""
    modes = failure_modes(results.dispersed)
    if modes.empty:
        return "<h2>Failure modes</h2><p>Every dispersed run met the requirement.</p>"
    rows = [[html.escape(mode), _q(f"failures:{mode}:count", r["count"]),
             _pct(f"failures:{mode}:fraction", r["fraction"]), html.escape(r["reason"]),
             ", ".join(_q(f"failures:{mode}:run_id:{i}", rid) for i, rid in enumerate(r["run_ids"]))]
            for mode, r in modes.iterrows()]
    note = ("<p>Dispersed runs that missed the requirement, by failure mode: the final status when "
            "it cannot succeed, else the first bound violated.</p>")
    return "<h2>Failure modes</h2>" + note + _table(
        ["failure mode", "runs", "of dispersed runs", "most frequent reason", "first run ids"], rows)


def statistics_section(results, columns, figures):
    """Statistics table of the histogram outputs and the histograms; returns HTML."""
    words, rows = _words(results), []
    for col in columns:
        s = stats.describe(results.ended_as_planned[col], QUOTED_PERCENTILES)
        values = [s["count"], s["mean"], s["std"], s["min"]] + list(s["percentiles"].values()) + [s["max"]]
        keys = ["n", "mean", "std", "min"] + [f"p{p}" for p in s["percentiles"]] + ["max"]
        rows.append([html.escape(label(col))]
                    + [_q(f"stat:{col}:{key}", v) for key, v in zip(keys, values)])
    if not rows:
        return f"<h2>{words.results}</h2><p>Fewer than two dispersed runs {words.reached}: no statistics.</p>"
    pct = [f"{p:g} %" for p in QUOTED_PERCENTILES]
    table = _table(["output", "runs", "mean", "σ", "min"] + pct + ["max"], rows)
    note = (f"<p>Over the {_q('orbit_n', len(results.ended_as_planned))} {words.ended} (status "
            f"{schema.normal_end_status(results.n_stages)}; the others are failure modes above) that have a "
            "finite value. σ: sample standard deviation; percentiles by linear interpolation.</p>")
    return f"<h2>{words.results}</h2>" + note + table + "".join(
        _figure_html(figures[col], f"{label(col)} is constant over these runs (to rounding): "
                                   "one bar." if is_constant(results.ended_as_planned[col]) else
                     f"Histogram of {label(col)}: mean (solid), mean ± σ "
                     "(dashed), 1 % and 99 % percentiles (red).") for col in columns)


def margins_section(results, columns, figures):
    """The TVC-loop margins of a ``montecarlo --margins`` campaign against their limits: a table
    and a histogram per margin column; '' when the runs table has none."""
    if not columns:
        return ""
    words, limits, rows = _words(results), margin_limits(results), []
    for col in columns:
        values = results.ended_as_planned[col].to_numpy(dtype=float)
        s = stats.describe(values, QUOTED_PERCENTILES)
        cells = [html.escape(label(col)), _q(f"margin:{col}:n", s["count"]), _q(f"margin:{col}:min", s["min"])]
        cells += [_q(f"margin:{col}:p{p}", v) for p, v in s["percentiles"].items()] + [_q(f"margin:{col}:max", s["max"])]
        if col in limits:
            side, bound, source = limits[col]
            finite = values[np.isfinite(values)]
            beyond = int(np.sum(finite < bound if side == "min" else finite > bound))
            cells += [("≥ " if side == "min" else "≤ ") + _q(f"margin:{col}:limit", bound) + f" ({html.escape(source)})",
                      _q(f"margin:{col}:beyond", beyond)
                      + (' <span class="fail">beyond the limit</span>' if beyond else ' <span class="pass">none</span>')]
        else:
            cells += ["—", "—"]
        rows.append(cells)
    pct = [f"{p:g} %" for p in QUOTED_PERCENTILES]
    note = (f"<p>The smallest TVC-loop margins along each run's ascent (<code>bellerophon montecarlo "
            f"--margins</code>: the loop broken at each nozzle command, docs/model.md §8.9), over the "
            f"{_q('margin_n', len(results.ended_as_planned))} {words.ended}, against the limits "
            "the campaign requirement or the vehicle's <code>[margins]</code> table sets (the lower gain "
            "margin of an unstable airframe must stay below minus the gain-margin limit).</p>")
    if results.vehicle_margins is None:
        note += ("<p>The vehicle file the manifest names could not be read: only the requirement's "
                 "limits are shown.</p>")
    table = _table(["margin", "runs", "min"] + pct + ["max", "limit", "runs beyond the limit"], rows)
    return "<h2>TVC-loop margins</h2>" + note + table + "".join(
        _figure_html(figures[col], f"Histogram of {label(col)}: mean (solid), mean ± σ (dashed), 1 % and 99 % "
                                   "percentiles (red)" + ("; bold dashed: the limit." if col in limits else "."))
        for col in columns if col in figures)


def insertion_section(results, figure):
    """Insertion scatter, its ellipses, the empirical regions, the coverage table that says
    which of the two to read; returns HTML."""
    runs = results.ended_as_planned
    orbit = runs[np.isfinite(runs["periapsis_alt_km"]) & np.isfinite(runs["apoapsis_alt_km"])]
    caption = ("Periapsis vs apoapsis altitude of the runs in orbit; dashed: 1σ/2σ/3σ Gaussian covariance "
               "ellipses (chi-square 2-dof contours enclosing 68.27/95.45/99.73 %); solid grey: empirical "
               "50/90/99 % highest-density regions; dash-dotted red: the requirement.")
    out = "<h2>Insertion dispersion</h2>" + _figure_html(figure, caption)
    if len(orbit) < 3:
        return out + "<p>Fewer than three dispersed runs in orbit: no ellipse, no empirical region.</p>"
    hp, ha = orbit["periapsis_alt_km"], orbit["apoapsis_alt_km"]
    ellipses = covariance_ellipses(hp, ha)
    rows = [[f"{e.n_sigma:g}σ", _q(f"ellipse:{e.n_sigma:g}:semi_major_km", e.semi_axes[0]),
             _q(f"ellipse:{e.n_sigma:g}:semi_minor_km", e.semi_axes[1]),
             _q(f"ellipse:{e.n_sigma:g}:angle_deg", e.angle_deg)] for e in ellipses]
    out += (f"<p>Ellipses fitted to the {_q('ellipse_n', len(orbit))} dispersed runs in orbit, "
            "centred on their mean; the angle is the major axis's from the periapsis axis.</p>"
            + _table(["ellipse", "semi-major [km]", "semi-minor [km]", "angle [deg]"], rows))
    return out + _contour_table(ellipses, gaussian_coverage(hp, ha), empirical_regions(hp, ha))


def _contour_table(ellipses, coverage, regions):
    """The Gaussian ellipses' and the empirical regions' coverage of the runs, and which to
    read (:func:`bellerophon.analysis.dispersion.contour_guidance`); returns HTML."""
    rows = []
    for e, c in zip(ellipses, coverage):
        key = f"ellipse:{e.n_sigma:g}"
        verdict = "" if c.consistent else ' <span class="fail">outside</span>'
        rows.append([f"{e.n_sigma:g}σ Gaussian ellipse (dashed)", _pct(f"{key}:probability", c.nominal),
                     _pct(f"{key}:coverage", c.coverage),
                     _pct(f"{key}:gaussian_low", c.low) + " – " + _pct(f"{key}:gaussian_high", c.high) + verdict,
                     _q(f"{key}:area_km2", math.pi * e.semi_axes[0] * e.semi_axes[1])])
    for r in regions.regions:
        key = f"region:{100 * r.level:g}"
        rows.append([f"empirical {100 * r.level:g} % region (solid)", _pct(f"{key}:level", r.level),
                     _pct(f"{key}:coverage", r.coverage), "—", _q(f"{key}:area_km2", r.area)])
    n = coverage[0].n
    if regions.regions:
        method = (
            "<p>Empirical regions: the smallest regions holding 50/90/99 % of the runs, estimated as "
            "highest-density regions (Hyndman 1996) of a Gaussian kernel density estimate in standardised "
            "coordinates, its bandwidth chosen by leave-one-out likelihood cross-validation "
            f"({_q('region:scott_multiple', regions.scott_multiple)} × Scott's rule: a kernel σ of "
            f"{_q('region:bandwidth:periapsis_km', regions.bandwidth[0])} km in periapsis and "
            f"{_q('region:bandwidth:apoapsis_km', regions.bandwidth[1])} km in apoapsis, over which a "
            "sharp edge such as the periapsis ceiling is blurred). They follow any shape, but are drawn "
            "from the same runs they are counted on, so each holds somewhat more of these runs than its "
            "level (the level is what it should hold of new runs); the 99 % region rests on the outermost "
            "1 % of the runs.</p>")
    else:
        method = f"<p>{html.escape(regions.note[:1].upper() + regions.note[1:])}.</p>"
    guidance = html.escape(contour_guidance(coverage, regions))
    return ("<h3>Gaussian ellipses or empirical regions?</h3>"
            f"<p>A run is inside an ellipse when its Mahalanobis distance from the mean is at most the "
            f"ellipse's radius. For {n} runs from a Gaussian cloud the count inside is binomial: a "
            "coverage outside the binomial 3σ (99.73 %) range says the cloud is not Gaussian, and the "
            "empirical regions are to be read instead.</p>" + method
            + _table(["contour", "meant to hold", "runs inside", f"a Gaussian cloud of {n} runs puts inside",
                      "area [km²]"], rows)
            + f'<p class="guidance"><strong>Which to read:</strong> {guidance}</p>')


def footprint_section(results, footprints, figures):
    """Impact footprints of the spent stages and the fairing: a map, CEP and ellipses each;
    returns HTML."""
    bodies = schema.spent_bodies(results.n_stages)
    found = {fp.body: fp for fp in footprints}
    out = ("<h2>Impact footprints</h2><p>After separation each spent stage and the fairing falls to the "
           "ground as a point mass with drag (docs/model.md §6.3). Over the dispersed runs with an impact, in "
           "local east/north km about run 0's impact (the nominal; the mean impact when run 0 has none). CEP "
           "(50 %), about the mean impact: from the sample, the median distance of the impacts from their "
           "mean; from the fitted ellipse, the radius holding 50 % of the bivariate normal with the sample "
           "covariance, by numerical integration. Ellipses: 1σ/2σ/3σ covariance ellipses (chi-square 2-dof "
           "contours enclosing 68.27/95.45/99.73 %); their angle is the major axis's from east, "
           "counter-clockwise.</p>")
    absent = [b for b in bodies if b not in found]
    if absent:
        out += ("<p>No footprint (fewer than three dispersed runs with an impact point): "
                + ", ".join(html.escape(body_label(b)) for b in absent) + ".</p>")
    if not footprints:
        return out
    nominal = results.runs[results.runs["run_id"] == 0]
    rows = []
    for fp in footprints:
        k = f"footprint:{fp.body}"
        when = "—"
        if fp.reference == "nominal":
            r = nominal.iloc[0]
            when = (_q(f"{k}:nominal_time_s", r.get(f"impact_time_{fp.body}_s", float("nan"))) + " s, "
                    + _q(f"{k}:nominal_speed_m_per_s", r.get(f"impact_speed_{fp.body}_m_per_s", float("nan"))) + " m/s")
        rows.append([html.escape(body_label(fp.body)), _q(f"{k}:n", fp.n), _q(f"{k}:missing", fp.missing),
                     _q(f"{k}:lat0_deg", fp.lat0_deg) + "°, " + _q(f"{k}:lon0_deg", fp.lon0_deg) + "° ("
                     + html.escape(fp.reference) + ")", when,
                     _q(f"{k}:mean_east_km", fp.mean_km[0]) + ", " + _q(f"{k}:mean_north_km", fp.mean_km[1]),
                     _q(f"{k}:cep_sample_km", fp.cep_sample_km), _q(f"{k}:cep_gaussian_km", fp.cep_gaussian_km)])
    out += _table(["body", "runs with an impact", "without", "origin: latitude, longitude",
                   "nominal impact time, speed", "mean impact east, north [km]", "CEP, sample [km]",
                   "CEP, fitted normal [km]"], rows)
    for fp in footprints:
        k = f"footprint:{fp.body}"
        rows = [[f"{e.n_sigma:g}σ", _pct(f"{k}:ellipse:{e.n_sigma:g}:probability", sigma_probability(e.n_sigma)),
                 _q(f"{k}:ellipse:{e.n_sigma:g}:semi_major_km", e.semi_axes[0]),
                 _q(f"{k}:ellipse:{e.n_sigma:g}:semi_minor_km", e.semi_axes[1]),
                 _q(f"{k}:ellipse:{e.n_sigma:g}:angle_deg", e.angle_deg),
                 _pct(f"{k}:ellipse:{e.n_sigma:g}:coverage", e.coverage)] for e in fp.ellipses]
        caption = (f"Impact footprint of the {body_label(fp.body)}: impacts of the dispersed runs, "
                   "run 0 (star), mean (+), 50 % CEP circles (solid: sample, dashed: fitted normal) and the "
                   "1σ/2σ/3σ ellipses.")
        out += (f"<h3>{html.escape(body_label(fp.body).capitalize())}</h3>" + _figure_html(figures[fp.body], caption)
                + _table(["ellipse", "encloses", "semi-major [km]", "semi-minor [km]", "angle from east [deg]",
                          "runs inside"], rows))
    return out


def fan_section(results, figures):
    """Trajectory fans; returns HTML."""
    if results.history is None:
        return ("<h2>Trajectory fans</h2><p>No <code>history.parquet</code> in the run directory: "
                "run the campaign with <code>--history-dt SECONDS</code> to get fans.</p>")
    if not figures:
        return ("<h2>Trajectory fans</h2><p>Nothing to show: <code>history.parquet</code> holds no "
                "dispersed run (run_id ≥ 1); every dispersed run errored before it logged a sample.</p>")
    parts = [_figure_html(p, f"{FAN_QUANTITIES[p.stem[4:]].label}: median and 1–99 % band "
                             "across the dispersed runs vs time, run 0 dashed; lower panel: runs "
                             "still flying.") for p in figures]
    return "<h2>Trajectory fans</h2>" + "".join(parts)


def sensitivity_section(results, sens, figure, prefix="sens"):
    """Tornado chart and its table; returns HTML."""
    words = _words(results)
    if sens is None:
        return (f"<h2>Sensitivity</h2><p>No ranking: it needs at least three {words.ended} "
                "and a numeric dispersed input with a spread.</p>")
    rows = [[html.escape(name), _q(f"{prefix}:{name}:spearman", r["spearman"]), _q(f"{prefix}:{name}:src", r["src"])]
            for name, r in sens.table.iterrows()]
    note = (f"<p>Dispersed inputs ranked by Spearman rank correlation with {html.escape(label(sens.output))} "
            f"over the {_q(f'{prefix}:n', sens.n)} {words.ended}; SRC: standardized regression "
            f"coefficients of a linear model with R² = {_q(f'{prefix}:r2', sens.r2)}.</p>")
    caption = "Tornado chart: rank correlation and standardized regression coefficient per input."
    return ("<h2>Sensitivity</h2>" + note + _figure_html(figure, caption)
            + _table(["input", "Spearman ρ", "SRC"], rows))


def worst_section(results, sens):
    """The worst runs, their inputs (most influential first) and rerun commands; returns HTML."""
    ranked = [] if sens is None else list(sens.table.index)
    inputs = ranked + [c for c in results.inputs if c not in ranked]
    key = results.key_output
    outputs = [key] if results.is_aircraft else ["periapsis_alt_km", "apoapsis_alt_km"]
    worst = worst_runs(results.dispersed, key, WORST_RUNS)
    rows, commands = [], []
    for rank, (_, r) in enumerate(worst.iterrows(), start=1):
        cells = [_q(f"worst:{rank}:run_id", r["run_id"]), html.escape(str(r["status"])),
                 html.escape(r["reason"])]
        cells += [_q(f"worst:{rank}:{col}", r[col]) if isinstance(r[col], (int, float, np.number))
                  else html.escape(str(r[col])) for col in outputs + inputs]
        rows.append(cells)
        commands.append(f"<li><code>{html.escape(rerun_command(results, int(r['run_id'])))}</code></li>")
    header = (["run", "status", "reason"] + [html.escape(label(c)) for c in outputs]
              + [html.escape(c) for c in inputs])
    return (f"<h2>The {len(worst)} worst runs (lowest {html.escape(label(key))})</h2>"
            "<p>Dispersed runs with no value (the flight errored) first; inputs in the file's "
            "units, the most influential first.</p>"
            + _table(header, rows, "wide")
            + "<p>Re-fly each one alone (same inputs, same row):</p><ol>" + "".join(commands) + "</ol>")


COMPARED_COLUMNS = ("periapsis_alt_km", "apoapsis_alt_km", "eccentricity", "inclination_deg",
                    "alt_change_m", "min_airspeed_m_per_s", "min_load_factor_ratio", "max_load_factor_ratio")
"""Outputs whose statistics the comparison of two campaigns shows side by side, where both have them."""


def _same_draws(a, b):
    """True when both campaigns drew the same inputs for every run id they share (same seed and
    dispersions: a paired comparison); False otherwise."""
    cols = [c for c in a.inputs if c in b.inputs]
    if not cols or a.inputs != b.inputs:
        return False
    ids = np.intersect1d(a.runs["run_id"], b.runs["run_id"])
    left = a.runs.set_index("run_id").loc[ids, cols].to_numpy(dtype=float)
    right = b.runs.set_index("run_id").loc[ids, cols].to_numpy(dtype=float)
    return bool(np.array_equal(left, right, equal_nan=True))


def comparison_section(results, other, figure):
    """This campaign beside another (``bellerophon report A --compare B``): success, its
    intervals and the runs needed under each one's requirement, and the output statistics."""
    both = (results, other)
    names = [html.escape(r.name) for r in both]
    if names[0] == names[1]:
        names = [html.escape(f"{r.name} ({r.run_dir.name})") for r in both]
    rows = []

    def row(label, cells):
        rows.append([label] + cells)
    counts = [(len(r.dispersed), int(r.dispersed["success"].sum())) for r in both]
    row("dispersed runs", [_q(f"compare:{i}:n_runs", n) for i, (n, _) in enumerate(counts)])
    row("runs that met the requirement", [_q(f"compare:{i}:n_success", k) for i, (_, k) in enumerate(counts)])
    row("success rate", [_pct(f"compare:{i}:success_rate", k / n if n else float("nan"))
                         for i, (n, k) in enumerate(counts)])
    cells = []
    for i, (n, k) in enumerate(counts):
        lo, hi = stats.clopper_pearson(k, n, INTERVAL_CONFIDENCE)
        cells.append("[" + _pct(f"compare:{i}:success_ci_low", lo) + ", " + _pct(f"compare:{i}:success_ci_high", hi)
                     + "]")
    row(f"{100 * INTERVAL_CONFIDENCE:g} % interval (Clopper–Pearson)", cells)
    cells = []
    for i, ((n, k), r) in enumerate(zip(counts, both)):
        lower = stats.lower_bound(k, n, r.requirement.confidence_ratio)
        verdict = "demonstrated" if lower >= r.requirement.success_ratio else "not demonstrated"
        cells.append(_pct(f"compare:{i}:success_lower_bound", lower) +
                     f" at {100 * r.requirement.confidence_ratio:g} %: {verdict} "
                     f"(p = {100 * r.requirement.success_ratio:g} %)")
    row("one-sided lower bound", cells)
    row("runs needed in all with the failures seen (if no further run fails)",
        [_q(f"compare:{i}:runs_needed_observed",
            stats.runs_needed(r.requirement.success_ratio, r.requirement.confidence_ratio, n - k))
         for i, ((n, k), r) in enumerate(zip(counts, both))])
    for col in COMPARED_COLUMNS:
        if not all(col in r.ended_as_planned for r in both):
            continue
        for key, what in (("mean", "mean"), ("std", "σ"), ("min", "min")):
            row(f"{html.escape(label(col))}: {what}",
                [_q(f"compare:{i}:{col}:{key}", stats.describe(r.ended_as_planned[col], ())[key]) for i, r in enumerate(both)])
    paired = _same_draws(results, other)
    note = (f"<p>Beside this campaign: <code>{html.escape(str(other.run_dir))}</code>. The two drew "
            + ("<b>the same inputs for every run id they share</b> (same seed and dispersions): the "
               "difference is the vehicles', not the samples'." if paired else
               "<b>different inputs</b> (seed or dispersions differ): compare the intervals, not single runs.")
            + f" Statistics over each campaign's {_words(results).ended}.</p>")
    return ("<h2>Comparison</h2>" + note + f'<span data-q="compare:paired" data-value="{json.dumps(paired)}"></span>'
            + _table([""] + names, rows) + _figure_html(figure, f"{label(results.key_output)} of both "
                                                                "campaigns on common bins (log scale)."))


def page(title, body):
    """The whole HTML document: ``title`` (plain text) and ``body`` (HTML)."""
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{html.escape(title)}</title><style>{_CSS}</style></head>"
            f"<body>{body}</body></html>\n")
