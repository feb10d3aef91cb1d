"""What every figure family shares: the figure factory, axis labels, the PNG writer.

Each ``*_figure`` function of :mod:`bellerophon.figures` returns a
:class:`matplotlib.figure.Figure` made by :func:`new_figure`: drawn on an Agg canvas and never
registered with ``matplotlib.pyplot``, so no global figure state is created or leaked and nothing
needs closing; :func:`save` writes one as PNG. The ``*_figures`` functions write a set of PNGs and
return their paths. Column names and units are those of :mod:`bellerophon.flight.output`; axes show
the unit in brackets.
"""
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from bellerophon import units
from bellerophon.tables import atomic_write


DPI = 120
"""Resolution of the PNGs [dots per inch]."""
CONSTANT_SPREAD_RATIO = 1e-9
"""A sample whose spread (max − min) is at most this share of its largest magnitude is drawn
as one bar: its variation is rounding, and 40 bins cannot be made of it [-]."""


def is_constant(values):
    """True when the finite values are all equal to within :data:`CONSTANT_SPREAD_RATIO`
    (a campaign that does not disperse the masses has rounding-level burnout masses).

    Parameters
    ----------
    values : array_like of float
        Non-finite values are left out; at least one must be finite.

    Returns
    -------
    bool
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    return bool(np.ptp(x) <= CONSTANT_SPREAD_RATIO * np.max(np.abs(x)))


def label(column):
    """Axis label for a table column: words and unit, e.g. 'periapsis alt [km]'.

    Parameters
    ----------
    column : str
        A column name carrying its unit suffix (``periapsis_alt_km``, ``stage1.isp_vac_s``).

    Returns
    -------
    str
        The name without its suffix, underscores as spaces, and the unit in brackets (none
        for a dimensionless column).
    """
    suffix = units.unit_of(column)
    if not suffix:
        return column.replace("_", " ")
    unit = suffix.replace("_per_", "/").replace("_", " ")
    return f"{column[: -len(suffix) - 1].replace('_', ' ')} [{unit}]"


def new_figure(nrows=1, ncols=1, *, figsize=(8.0, 5.0), sharex=True, **gridspec):
    """A constrained-layout Figure on an Agg canvas and its axes (squeezed like subplots)."""
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=True, gridspec_kw=gridspec or None)
    for ax in np.atleast_1d(axes):
        ax.grid(True, alpha=0.3)
    return fig, axes


def save(fig, path):
    """Write a figure as PNG and release its drawing memory.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        A figure from one of the ``*_figure`` functions.
    path : str or pathlib.Path
        Output file; its folder must exist. Written atomically (:func:`bellerophon.tables.atomic_write`).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    atomic_write(path, lambda fh: fig.savefig(fh, format="png", dpi=DPI))
    fig.clear()
    return path
