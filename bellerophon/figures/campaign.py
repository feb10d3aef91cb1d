"""A Monte Carlo campaign's figures: output histograms (one campaign, or several on common bins),
the insertion scatter with its Gaussian ellipses and empirical regions, trajectory fans and the
sensitivity tornado."""
from pathlib import Path
from typing import Callable, NamedTuple

import numpy as np
from matplotlib.patches import Ellipse as EllipsePatch
from matplotlib.patches import PathPatch
from matplotlib.path import Path as MplPath

from bellerophon.analysis.bands import QUOTED_PERCENTILES, percentile_band
from bellerophon.analysis.dispersion import (covariance_ellipses, empirical_regions, gaussian_coverage,
                                             least_consistent, sigma_probability)
from bellerophon.figures.common import is_constant, label, new_figure, save
from bellerophon.results import stats


def histogram_figure(values, column, bins=40, limit=None):
    """Histogram of one campaign output with its mean, ±1σ and 1/99 percentiles marked.

    Parameters
    ----------
    values : array_like of float
        The output over the runs, in ``column``'s unit; non-finite values are left out and
        counted in the title; at least two must be finite. A constant sample
        (:func:`is_constant`) is drawn as one bar at its value, titled "constant".
    column : str
        Column name, for the axis label (:func:`label`).
    bins : int
        Number of bins.
    limit : (str, float), optional
        A bound the output must keep, ``("min", value)`` or ``("max", value)``, drawn as a bold
        dashed line (a vehicle's TVC-loop margin limit).

    Returns
    -------
    matplotlib.figure.Figure
    """
    x = np.asarray(values, dtype=float)
    s = stats.describe(x, QUOTED_PERCENTILES)
    mean, std, pct = s["mean"], s["std"], s["percentiles"]
    fig, ax = new_figure(figsize=(7.0, 4.5))
    without = f" ({s['non_finite']} without a value)" if s["non_finite"] else ""
    if is_constant(x):
        return _constant_histogram(fig, ax, x[np.isfinite(x)], column, s, without)
    ax.hist(x[np.isfinite(x)], bins=bins, color="C0", alpha=0.75)
    ax.axvline(mean, color="k", lw=1.5, label=f"mean = {mean:.5g}")
    for sign in (-1, 1):
        ax.axvline(mean + sign * std, color="k", ls="--", lw=1,
                   label=f"mean ± σ (σ = {std:.3g})" if sign < 0 else None)
    ax.axvline(pct["1"], color="C3", ls=":", lw=1.5, label=f"1 % = {pct['1']:.5g}")
    ax.axvline(pct["99"], color="C3", ls="-.", lw=1.5, label=f"99 % = {pct['99']:.5g}")
    if limit is not None:
        side, bound = limit
        ax.axvline(bound, color="k", ls="--", lw=2.5, label=f"limit {'≥' if side == 'min' else '≤'} {bound:g}")
    ax.set_xlabel(label(column))
    ax.set_ylabel("runs")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{label(column)}: {s['count']} runs" + without)
    return fig


def comparison_histogram_figure(samples, column, bins=40, minimum=None):
    """Histograms of one output for several campaigns on common bins, with each mean marked.

    ``samples``: {campaign name: values in ``column``'s unit}; non-finite values are left out.
    ``minimum``: a requirement's lower bound on the column, drawn as a red line.
    """
    finite = {name: np.asarray(v, dtype=float)[np.isfinite(np.asarray(v, dtype=float))] for name, v in samples.items()}
    pooled = np.concatenate(list(finite.values()))
    edges = np.histogram_bin_edges(pooled, bins=bins) if len(pooled) and np.ptp(pooled) > 0 else bins
    fig, ax = new_figure(figsize=(7.0, 4.5))
    for i, (name, x) in enumerate(finite.items()):
        if not len(x):
            continue
        std = float(np.std(x, ddof=1)) if len(x) > 1 else float("nan")
        ax.hist(x, bins=edges, color=f"C{i}", alpha=0.5, label=f"{name}: {len(x)} runs, σ = {std:.3g}")
        ax.axvline(float(np.mean(x)), color=f"C{i}", lw=1.5)
    if minimum is not None:
        ax.axvline(minimum, color="C3", ls="--", lw=1.5, label=f"requirement ≥ {minimum:g}")
    ax.set_yscale("log")
    ax.set_xlabel(label(column))
    ax.set_ylabel("runs (log scale)")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{label(column)}: " + " vs ".join(finite) + " (means: vertical lines)")
    return fig


def _constant_histogram(fig, ax, finite, column, s, without):
    """One bar holding every run, for a sample :func:`is_constant` calls constant."""
    value = s["mean"]
    half = 0.01 * abs(value) if value != 0.0 else 0.5           # bar half-width, for the eye
    ax.bar([value], [finite.size], width=2 * half, color="C0", alpha=0.75,
           label=f"every run = {value:.10g}")
    ax.set_xlim(value - 5 * half, value + 5 * half)
    ax.set_xlabel(label(column))
    ax.set_ylabel("runs")
    ax.legend(loc="best", fontsize=8)
    spread = float(np.ptp(finite))
    ax.set_title(f"{label(column)}: {s['count']} runs, constant"
                 + (f" (spread {spread:.2g})" if spread else "") + without)
    return fig


REGION_STYLES = ("0.05", "0.35", "0.6")
"""Line colours of the empirical regions, innermost (50 %) first: solid, dark to light grey."""


def _region_patch(region, color, label):
    """An unfilled PathPatch outlining an empirical region (every ring, holes included)."""
    verts = np.concatenate([np.vstack([r, r[:1]]) for r in region.rings])
    codes = np.concatenate([[MplPath.MOVETO] + [MplPath.LINETO] * (len(r) - 1) + [MplPath.CLOSEPOLY]
                            for r in region.rings])
    return PathPatch(MplPath(verts, codes), fill=False, edgecolor=color, lw=1.6, ls="-", label=label)


def _contour_verdict(coverage, regions):
    """A short line for the figure: which contours to read (the rule of
    :func:`bellerophon.analysis.dispersion.contour_guidance`)."""
    if regions.degenerate or not coverage:
        return "no spread to contour: read the points"
    worst = least_consistent(coverage)
    if worst.consistent:
        return "every ellipse holds its nominal share: the cloud is consistent with a Gaussian"
    return (f"{worst.n_sigma:g}σ ellipse holds {100 * worst.coverage:.1f} %, not {100 * worst.nominal:.2f} %: "
            + ("not Gaussian, read the solid empirical regions" if regions.regions
               else "not Gaussian, too few runs for empirical regions"))


def insertion_scatter_figure(runs, periapsis_min_km=None):
    """Periapsis vs apoapsis altitude of the runs in orbit, Gaussian ellipses and empirical
    regions, requirement.

    Only runs whose status is ``orbit`` are drawn (a suborbital or impact "periapsis" lies
    thousands of km below the surface and would hide the dispersion); the title counts the
    others. The 1σ, 2σ and 3σ ellipses (dashed) are chi-square contours with 2 degrees of
    freedom that enclose the 1-D ±nσ probabilities 68.27 %, 95.45 %, 99.73 %
    (:func:`bellerophon.analysis.dispersion.ellipse_scale`), fitted to the dispersed runs (run_id ≥ 1) in
    orbit; the legend gives the fraction of those runs each ellipse actually holds. The solid
    grey lines are the empirical 50/90/99 % highest-density regions
    (:func:`bellerophon.analysis.dispersion.empirical_regions`, not drawn for fewer than 30 runs or
    a degenerate cloud, which a note in the plot says), which follow a cloud that is not
    elliptical; the title's second line says which of the two to read
    (:func:`bellerophon.analysis.dispersion.gaussian_coverage`). Run 0, the undispersed nominal,
    is drawn as a star.

    Parameters
    ----------
    runs : pandas.DataFrame
        Columns ``run_id``, ``periapsis_alt_km``, ``apoapsis_alt_km`` [km], ``status`` and
        ``success`` (bool: met the requirement).
    periapsis_min_km : float, optional
        Required minimum periapsis altitude [km], drawn as a vertical line.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = new_figure(figsize=(10.5, 6.0))
    hp = runs["periapsis_alt_km"].to_numpy(dtype=float)
    ha = runs["apoapsis_alt_km"].to_numpy(dtype=float)
    in_orbit = (runs["status"].to_numpy() == "orbit") & np.isfinite(hp) & np.isfinite(ha)
    nominal = runs["run_id"].to_numpy() == 0
    orbit = in_orbit & ~nominal
    ok = runs["success"].to_numpy(dtype=bool)
    ax.scatter(hp[orbit & ok], ha[orbit & ok], s=8, color="C0", alpha=0.6,
               label=f"met requirement ({np.sum(orbit & ok)} runs)")
    ax.scatter(hp[orbit & ~ok], ha[orbit & ~ok], s=14, color="C3", marker="x",
               label=f"missed requirement ({np.sum(orbit & ~ok)} runs)")
    verdict = ""
    if orbit.sum() >= 3:
        for e, color in zip(covariance_ellipses(hp[orbit], ha[orbit]), ("C2", "C1", "C4")):
            p = 100 * sigma_probability(e.n_sigma)
            ax.add_patch(EllipsePatch(e.center, 2 * e.semi_axes[0], 2 * e.semi_axes[1],
                                      angle=e.angle_deg, fill=False, color=color, lw=1.5, ls="--",
                                      label=f"{e.n_sigma:g}σ Gaussian ellipse (nominal {p:.2f} %; "
                                            f"holds {100 * e.coverage:.1f} %)"))
        regions = empirical_regions(hp[orbit], ha[orbit])
        for region, color in zip(regions.regions, REGION_STYLES):
            ax.add_patch(_region_patch(region, color, f"empirical {100 * region.level:g} % region "
                                                      f"(holds {100 * region.coverage:.1f} %)"))
        if regions.note:
            ax.text(0.01, 0.01, regions.note, transform=ax.transAxes, fontsize=7, color="0.3",
                    va="bottom", ha="left", wrap=True)
        verdict = "\n" + _contour_verdict(gaussian_coverage(hp[orbit], ha[orbit]), regions)
    if (in_orbit & nominal).any():
        ax.plot(hp[in_orbit & nominal], ha[in_orbit & nominal], "*", ms=14, color="k", ls="none",
                label="run 0 (nominal)")
    if periapsis_min_km is not None:
        ax.axvline(periapsis_min_km, color="C3", ls="-.", lw=1.5,
                   label=f"requirement: periapsis ≥ {periapsis_min_km:g} km")
    ax.set_xlabel("periapsis altitude [km]")
    ax.set_ylabel("apoapsis altitude [km]")
    others = int(np.sum(~in_orbit & ~nominal))
    ax.set_title(f"Insertion dispersion: {orbit.sum()} dispersed runs in orbit"
                 + (f" ({others} without an orbit not shown)" if others else "") + verdict, fontsize=10)
    ax.autoscale_view()
    fig.legend(*ax.get_legend_handles_labels(), loc="outside right upper", fontsize=8)
    return fig


class FanQuantity(NamedTuple):
    """A quantity drawn as a trajectory fan: its label, unit, the columns it needs and how
    to compute it from a history table."""

    label: str
    unit: str
    columns: tuple
    values: Callable


FAN_QUANTITIES = {
    "alt": FanQuantity("geodetic altitude", "km", ("alt_m",), lambda h: h["alt_m"] / 1e3),
    "speed": FanQuantity("inertial speed", "km/s", ("speed_eci_m_per_s",),
                         lambda h: h["speed_eci_m_per_s"] / 1e3),
    "pitch_error": FanQuantity("pitch tracking error θ − θ_cmd", "deg",
                               ("pitch_deg", "pitch_cmd_deg"),
                               lambda h: h["pitch_deg"] - h["pitch_cmd_deg"]),
    "tvc_delta": FanQuantity("TVC nutation δ", "deg", ("tvc_delta_deg",),
                             lambda h: h["tvc_delta_deg"]),
}
"""Fan name -> quantity, for :func:`fan_figure` and :func:`fan_figures`."""


def fan_figure(history, name):
    """Trajectory fan: median and 1–99 % band across runs vs time, and runs still flying.

    Parameters
    ----------
    history : pandas.DataFrame
        Long-format campaign history: ``run_id``, ``t_s`` and the columns of
        ``FAN_QUANTITIES[name]``, every run on the same time grid. The band is over the
        dispersed runs (run_id ≥ 1), of which there must be at least one; run 0 (the
        undispersed nominal), when present, is drawn as a line.
    name : str
        A key of :data:`FAN_QUANTITIES`.

    Returns
    -------
    matplotlib.figure.Figure
    """
    q = FAN_QUANTITIES[name]
    values = q.values(history)
    nominal = (history["run_id"] == 0).to_numpy()
    if nominal.all():
        raise ValueError("a fan needs the history of at least one dispersed run (run_id >= 1)")
    band = percentile_band(history[~nominal], values[~nominal])
    fig, (ax, ax_n) = new_figure(2, 1, height_ratios=(4, 1))
    t = band.index.to_numpy()
    ax.fill_between(t, band["p1"], band["p99"], color="C0", alpha=0.3, label="1–99 % of runs")
    ax.plot(t, band["p50"], color="C0", label="median")
    if nominal.any():
        ax.plot(history["t_s"][nominal], values[nominal], color="k", ls="--", lw=1,
                label="run 0 (nominal)")
    ax.set_ylabel(f"{q.label} [{q.unit}]")
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{q.label}: {int(band['n'].max())} dispersed runs")
    ax_n.plot(t, band["n"], color="0.3", drawstyle="steps-post")
    ax_n.set_ylabel("runs flying")
    ax_n.set_ylim(0, None)
    ax_n.set_xlabel("time [s]")
    return fig


def fan_figures(history, out_dir):
    """Write ``fan_<name>.png`` for each :data:`FAN_QUANTITIES` entry the history has columns for.

    Parameters
    ----------
    history : pandas.DataFrame
        Long-format campaign history (see :func:`fan_figure`).
    out_dir : str or pathlib.Path
        Existing folder.

    Returns
    -------
    list of pathlib.Path
        Empty when the history holds no dispersed run (run_id ≥ 1): a fan needs one.
    """
    if not (history["run_id"] != 0).any():
        return []
    return [save(fan_figure(history, name), Path(out_dir) / f"fan_{name}.png")
            for name, q in FAN_QUANTITIES.items() if set(q.columns) <= set(history.columns)]


def tornado_figure(sens, top=15):
    """Tornado chart: the inputs ranked by |Spearman rank correlation| with one output.

    Each input has two bars: its Spearman rank correlation and its standardized regression
    coefficient (SRC), both in [-1, 1]; the title gives the R² of the regression.

    Parameters
    ----------
    sens : bellerophon.analysis.sensitivity.Sensitivity
        From :func:`bellerophon.analysis.sensitivity.sensitivity`.
    top : int
        Most inputs shown (the highest ranked).

    Returns
    -------
    matplotlib.figure.Figure
    """
    table = sens.table.head(top).iloc[::-1]               # the strongest at the top
    fig, ax = new_figure(figsize=(8.0, 1.2 + 0.42 * max(len(table), 1)))
    y = np.arange(len(table))
    ax.barh(y + 0.2, table["spearman"], height=0.4, color="C0", label="Spearman rank correlation ρ")
    ax.barh(y - 0.2, table["src"], height=0.4, color="C1", label="standardized regression coef. SRC")
    ax.set_yticks(y, table.index, fontsize=8)
    ax.axvline(0.0, color="k", lw=0.8)
    ax.set_xlim(-1.05, 1.05)
    ax.set_xlabel("rank correlation ρ, standardized coefficient SRC [-]")
    ax.set_title(f"Sensitivity of {label(sens.output)} ({sens.n} runs, SRC model R² = {sens.r2:.3f})",
                 fontsize=10)
    ax.legend(loc="lower right", fontsize=8)
    return fig
