"""A parameter sweep's figures: one summary column against one swept key (a curve), or over two
(a filled contour map), with the requirement's bounds and the points that miss it."""
import numpy as np

from bellerophon.figures.common import CONSTANT_SPREAD_RATIO, label, new_figure


def _sweep_points(runs, requirement):
    """(grid runs sorted by run_id, status accepted by the requirement, meets the requirement)."""
    grid = runs[runs["run_id"] != 0].sort_values("run_id", kind="stable")
    status_ok = grid["status"].astype(str).isin(list(requirement.statuses)).to_numpy()
    success = (grid["success"] if "success" in grid else requirement.evaluate(grid)[0]).to_numpy(dtype=bool)
    return grid, status_ok, success


def _requirement_bounds(requirement, columns=None):
    """[(column, bound, 'min' | 'max', 'column ≥ bound')] of the requirement (only ``columns``,
    when given)."""
    out = [(c, b, "min", f"{c} ≥ {b:g}") for c, b in requirement.minimum.items()]
    out += [(c, b, "max", f"{c} ≤ {b:g}") for c, b in requirement.maximum.items()]
    return [x for x in out if columns is None or x[0] in columns]


def _failed_label(grid, failed, statuses):
    counts = grid.loc[failed, "status"].astype(str).value_counts()
    return (f"no {' | '.join(statuses)} (" + ", ".join(f"{k} {v}" for k, v in counts.items()) + ")")


def _nominal(runs, columns):
    """Run 0's row (a Series) when it is in the table and its coordinates are finite, else None."""
    nominal = runs[runs["run_id"] == 0]
    if not len(nominal):
        return None
    row = nominal.iloc[0]
    return row if all(np.isfinite(float(row[c])) for c in columns) else None


def sweep_curve_figure(runs, path, column, requirement):
    """1-D sweep: one summary column against the swept parameter, with the requirement.

    The grid points whose status the requirement accepts (``orbit``) are joined by a line; those
    that meet the requirement are dots and those that miss it (a bound on any column) red crosses.
    A point without such a status (an impact: its "periapsis" lies thousands of km below the
    surface) is a triangle at the foot of the axes, counted by status in the legend. Each bound
    the requirement puts on ``column`` is a dashed horizontal line. Run 0 (the nominal vehicle)
    is a star.

    Parameters
    ----------
    runs : pandas.DataFrame
        A sweep's runs table: ``run_id``, ``status``, ``success``, the input column ``path`` and
        ``column``. Run k >= 1 is grid point k - 1.
    path : str
        The swept vehicle key (its input column).
    column : str
        Summary column to draw.
    requirement : bellerophon.results.requirement.Requirement

    Returns
    -------
    matplotlib.figure.Figure
    """
    grid, status_ok, success = _sweep_points(runs, requirement)
    x = grid[path].to_numpy(dtype=float)
    y = grid[column].to_numpy(dtype=float)
    flown = status_ok & np.isfinite(y)
    order = np.argsort(x[flown], kind="stable")
    fig, ax = new_figure(figsize=(7.5, 4.8))
    ax.plot(x[flown][order], y[flown][order], "-", color="C0", lw=1.2, zorder=1)
    good, bad = flown & success, flown & ~success
    ax.plot(x[good], y[good], "o", color="C0", ms=5, ls="none", label=f"meets the requirement ({good.sum()})")
    if bad.any():
        ax.plot(x[bad], y[bad], "X", color="C3", ms=8, ls="none", label=f"misses the requirement ({bad.sum()})")
    failed = ~flown
    if failed.any():
        ax.plot(x[failed], np.full(failed.sum(), 0.03), "v", color="k", ms=7, ls="none",
                transform=ax.get_xaxis_transform(), label=_failed_label(grid, failed, requirement.statuses))
    for _, bound, _, text in _requirement_bounds(requirement, [column]):
        ax.axhline(bound, color="k", ls="--", lw=1.5, label=f"requirement: {text}")
    nominal = _nominal(runs, [path, column])
    if nominal is not None and str(nominal["status"]) in requirement.statuses:
        ax.plot([float(nominal[path])], [float(nominal[column])], "*", ms=14, color="k", ls="none",
                label="run 0 (nominal)")
    ax.set_xlabel(label(path))
    ax.set_ylabel(label(column))
    ax.set_title(f"{label(column)} vs {label(path)}: {good.sum()}/{len(grid)} points meet the requirement",
                 fontsize=10)
    ax.legend(loc="best", fontsize=8)
    return fig


def sweep_contour_figure(runs, axes, column, requirement):
    """2-D sweep: a filled contour map of one summary column over the grid, with the requirement.

    The first axis is x, the second y. The map is drawn from the grid points whose status the
    requirement accepts (``orbit``); the others are left blank, hatched and crossed, and counted by
    status in the legend (a suborbital "periapsis" thousands of km below the surface would swamp
    the colour scale). Each requirement bound (on any column, e.g. ``periapsis_alt_km ≥ 300``) is
    the bold black contour of its column at the bound, where the grid crosses it, drawn from every
    finite value (a suborbital periapsis is still the periapsis, so the contour follows the bound
    across a blank region). Grid points that meet the requirement are small white dots, those in
    orbit that miss it red rings; run 0 (the nominal vehicle) is a star.

    Parameters
    ----------
    runs : pandas.DataFrame
        A sweep's runs table: ``run_id``, ``status``, ``success``, ``column`` and every bounded
        column. Run k >= 1 is grid point k - 1 in row-major order (the second axis fastest).
    axes : sequence of (str, array_like)
        The two axes: (swept vehicle key, its values).
    column : str
        Summary column to draw.
    requirement : bellerophon.results.requirement.Requirement

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from bellerophon.montecarlo.sampling import grid_indices

    (px, xs), (py, ys) = axes
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    grid, status_ok, success = _sweep_points(runs, requirement)
    i, j = grid_indices((xs.size, ys.size), grid["run_id"].to_numpy())
    X, Y = np.meshgrid(xs, ys, indexing="ij")

    def field(column_name, where):
        z = np.full(X.shape, np.nan)
        values = grid[column_name].to_numpy(dtype=float)
        z[i[where], j[where]] = values[where]
        return np.ma.masked_invalid(z)

    def marker(**style):
        return Line2D([], [], ls="none", **style)

    fig, ax = new_figure(figsize=(8.5, 6.8))
    ax.grid(False)
    legend = []                                     # (handle, label)
    z = field(column, status_ok)
    if z.count():
        lo, hi = float(z.min()), float(z.max())
        if hi - lo <= CONSTANT_SPREAD_RATIO * max(abs(lo), abs(hi), 1e-300):
            half = 0.01 * abs(lo) if lo != 0 else 0.5
            levels = [lo - half, lo + half]
        else:
            levels = 14
        filled = ax.contourf(X, Y, z, levels=levels, cmap="viridis")
        fig.colorbar(filled, ax=ax, label=label(column))
    for col, bound, side, text in _requirement_bounds(requirement):
        zb = field(col, np.ones(len(grid), dtype=bool))
        v = zb.compressed()
        if v.size and v.min() < bound < v.max():
            ax.contour(X, Y, zb, levels=[bound], colors="k", linewidths=2.8)
            legend.append((Line2D([], [], color="k", lw=2.8), f"requirement: {text}"))
            continue
        holds = v.size and (np.all(v >= bound) if side == "min" else np.all(v <= bound))
        where = "no grid point has a value" if not v.size else \
            "met at every grid point" if holds else "met at no grid point"
        legend.append((Line2D([], [], color="k", lw=2.8, ls=":"), f"requirement: {text} ({where})"))
    failed = ~status_ok
    if failed.any():
        flag = np.zeros(X.shape)
        flag[i[failed], j[failed]] = 1.0
        with matplotlib.rc_context({"hatch.color": "0.45", "hatch.linewidth": 0.7}):
            ax.contourf(X, Y, flag, levels=[0.5, 1.5], colors="none", hatches=["//"])
            hatch = Patch(facecolor="none", edgecolor="0.45", hatch="//", lw=0)
        cross = dict(marker="x", ms=7, mew=1.5, color="k")
        ax.plot(X[i[failed], j[failed]], Y[i[failed], j[failed]], ls="none", clip_on=False, **cross)
        legend.append(((hatch, marker(**cross)), _failed_label(grid, failed, requirement.statuses)))
    good, bad = status_ok & success, status_ok & ~success
    dot = dict(marker="o", ms=3.5, mfc="w", mec="k", mew=0.5)
    ring = dict(marker="o", ms=6, mfc="none", mec="C3", mew=1.2)
    for where, style, text in ((good, dot, f"meets the requirement ({good.sum()})"),
                               (bad, ring, f"in {' | '.join(requirement.statuses)}, misses the requirement "
                                           f"({bad.sum()})")):
        if where.any():
            ax.plot(X[i[where], j[where]], Y[i[where], j[where]], ls="none", clip_on=False, **style)
            legend.append((marker(**style), text))
    nominal = _nominal(runs, [px, py])
    if nominal is not None:
        star = dict(marker="*", ms=15, color="k", mfc="w")
        ax.plot([float(nominal[px])], [float(nominal[py])], ls="none", clip_on=False, **star)
        legend.append((marker(**star), "run 0 (nominal)"))
    ax.set_xlabel(label(px))
    ax.set_ylabel(label(py))
    ax.set_title(f"{label(column)}: {good.sum()}/{len(grid)} grid points meet the requirement", fontsize=10)
    if legend:
        handles, labels = zip(*legend)
        fig.legend(handles, labels, loc="outside lower center", ncol=2, fontsize=8)
    return fig
