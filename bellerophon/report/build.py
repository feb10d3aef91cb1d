"""``build_report``: a campaign's figures and one self-contained ``report.html``.

Reads a run directory (:func:`bellerophon.report.reader.load_run_dir`), recomputes every number
it quotes from the runs table (:mod:`bellerophon.results.stats`, :mod:`bellerophon.analysis`),
draws the figures (:mod:`bellerophon.figures`) and writes the page (:mod:`bellerophon.report.html`).
"""
from pathlib import Path

import numpy as np

from bellerophon.analysis.footprints import impact_footprint
from bellerophon.analysis.sensitivity import sensitivity
from bellerophon.figures import campaign as figures
from bellerophon.figures.common import save
from bellerophon.figures.footprint import footprint_figure
from bellerophon.flight import output as schema
from bellerophon.report import html
from bellerophon.report.reader import load_run_dir, margin_limits, stage_count
from bellerophon.tables import prepare_out_dir, write_text


def histogram_columns(runs, n_stages=None):
    """Outputs that get a histogram, in report order, as far as ``runs`` has them with at
    least two finite values.

    Periapsis, apoapsis, eccentricity, inclination, delivered Isp per stage, final mass and
    burnout mass per stage; ``n_stages`` as recorded in the manifest
    (:attr:`CampaignResults.n_stages`), else from the columns. The TVC-loop margins have their own
    section (:func:`margin_columns`).
    """
    if n_stages == 0:                   # an aircraft: every numeric summary column
        wanted = [c.name for c in schema.summary_columns(0) if c.name not in ("status", "reason")]
        return [c for c in wanted if c in runs.columns and np.isfinite(runs[c].to_numpy(dtype=float)).sum() >= 2]
    n = n_stages or stage_count(runs.columns)
    wanted = (["periapsis_alt_km", "apoapsis_alt_km", "eccentricity", "inclination_deg"]
              + [f"isp_stage{k}_s" for k in range(1, n + 1)] + ["final_mass_kg"]
              + [f"burnout_mass_stage{k}_kg" for k in range(1, n + 1)])
    return [c for c in wanted
            if c in runs.columns and np.isfinite(runs[c].to_numpy(dtype=float)).sum() >= 2]


def margin_columns(runs):
    """The TVC-loop margin columns of a ``montecarlo --margins`` campaign that ``runs`` has."""
    return [c.name for c in schema.MARGIN_COLUMNS if c.name in runs.columns]


def build_report(run_dir, out_dir=None, compare=None):
    """Write a campaign's figures (PNG) and ``report.html``.

    Parameters
    ----------
    run_dir : str or pathlib.Path
        A ``bellerophon montecarlo`` output directory (see :func:`load_run_dir`).
    out_dir : str or pathlib.Path, optional
        Where to write; default ``RUN_DIR/report``. Created if missing, and proved writable
        before any figure is drawn. Every file is written atomically
        (:mod:`bellerophon.tables`): an interrupted or failed write leaves no half file.
    compare : str or pathlib.Path, optional
        A second campaign's output directory: the report adds a comparison section (success,
        intervals, runs needed, orbit statistics side by side, periapsis histograms).

    Returns
    -------
    pathlib.Path
        The ``report.html`` written.

    Raises
    ------
    bellerophon.errors.InputError
        See :func:`load_run_dir`; and an output directory that cannot be created or written.
    OSError
        A write failed (full disk): it names the file.
    """
    results = load_run_dir(run_dir)
    other = load_run_dir(compare) if compare is not None else None
    out = prepare_out_dir(Path(out_dir) if out_dir is not None else results.run_dir / "report")

    ended = results.ended_as_planned
    columns = histogram_columns(ended, results.n_stages)
    hist = {c: save(figures.histogram_figure(ended[c], c), out / f"hist_{c}.png") for c in columns}
    margins, limits = margin_columns(ended), margin_limits(results)
    margin_hist = {c: save(figures.histogram_figure(ended[c], c, limit=limits[c][:2] if c in limits else None),
                           out / f"hist_{c}.png")
                   for c in margins if np.isfinite(ended[c].to_numpy(dtype=float)).sum() >= 2}
    launcher = not results.is_aircraft
    scatter = save(figures.insertion_scatter_figure(results.runs, results.periapsis_min_km),
                   out / "insertion_scatter.png") if launcher else None
    fans = [] if results.history is None or not launcher else figures.fan_figures(results.history, out)
    footprints = [fp for b in (schema.spent_bodies(results.n_stages) if launcher else ())
                  if (fp := impact_footprint(results.runs, b)) is not None]
    footprint_figures = {fp.body: save(footprint_figure(fp), out / f"footprint_{fp.body}.png")
                         for fp in footprints}
    key = results.key_output
    sens = sensitivity(ended, results.inputs, key) if len(ended) >= 3 else None
    if sens is None or sens.table.empty:
        sens, tornado = None, None
    else:
        tornado = save(figures.tornado_figure(sens),
                       out / ("tornado_periapsis.png" if launcher else f"tornado_{key}.png"))
    margin_sens = None                   # montecarlo --margins: which dispersion drives the phase margin
    col = "min_phase_margin_deg"
    if col in ended and np.isfinite(ended[col].to_numpy(dtype=float)).sum() >= 3:
        margin_sens = sensitivity(ended[np.isfinite(ended[col].to_numpy(dtype=float))], results.inputs, col)
        if margin_sens.table.empty:
            margin_sens = None
    margin_tornado = (save(figures.tornado_figure(margin_sens), out / "tornado_min_phase_margin.png")
                      if margin_sens is not None else None)

    comparison = ""
    if other is not None:
        names = ((results.name, other.name) if results.name != other.name
                 else (str(results.run_dir.name), str(other.run_dir.name)))
        figure = save(figures.comparison_histogram_figure(
            {names[0]: results.ended_as_planned[key], names[1]: other.ended_as_planned[key]}, key,
            minimum=results.requirement.minimum.get(key)), out / f"compare_{key}.png")
        comparison = html.comparison_section(results, other, figure)
    body = "".join([
        html.header_section(results),
        html.nominal_section(results),
        html.success_section(results),
        comparison,
        html.failure_section(results),
        html.statistics_section(results, columns, hist),
        html.margins_section(results, margins, margin_hist),
        html.insertion_section(results, scatter) if launcher else "",
        html.footprint_section(results, footprints, footprint_figures) if launcher else "",
        html.fan_section(results, fans) if launcher else "",
        html.sensitivity_section(results, sens, tornado),
        html.sensitivity_section(results, margin_sens, margin_tornado, "sens_margin") if margin_sens is not None else "",
        html.worst_section(results, sens),
    ])
    return write_text(html.page(f"bellerophon report: {results.name}", body), out / "report.html")
