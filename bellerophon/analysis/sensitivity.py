"""Which dispersed inputs drive a campaign output: Spearman rank correlations and standardized
regression coefficients (Saltelli et al., *Global Sensitivity Analysis: The Primer* (2008) §1.2)."""
from dataclasses import dataclass

import numpy as np
import pandas as pd


@dataclass(frozen=True)
class Sensitivity:
    """How the dispersed inputs drive one output.

    Attributes
    ----------
    output : str
        The output column, e.g. ``periapsis_alt_km``.
    table : pandas.DataFrame
        Index: input column; columns ``spearman`` (rank correlation with the output, [-]) and
        ``src`` (standardized regression coefficient, [-]); sorted by decreasing |spearman|.
    r2 : float
        Coefficient of determination of the linear model behind ``src`` [-]: SRCs explain
        the output only as far as r2 is close to 1. ``src`` and ``r2`` are NaN when there are
        no more runs than regression coefficients.
    n : int
        Runs used (those with a finite output).
    """

    output: str
    table: pd.DataFrame
    r2: float
    n: int


def sensitivity(runs, inputs, output="periapsis_alt_km"):
    """Rank correlations and standardized regression coefficients of the inputs with an output.

    SRC_j is the least-squares coefficient of input j when output and inputs are all
    scaled to zero mean and unit standard deviation; for a linear model with independent
    inputs SRC_j² is input j's share of the output variance.

    Parameters
    ----------
    runs : pandas.DataFrame
        One row per run.
    inputs : sequence of str
        Dispersed-input columns; non-numeric and constant ones are left out.
    output : str
        Output column; runs where it is not finite are left out.

    Returns
    -------
    Sensitivity
    """
    rows = runs[np.isfinite(runs[output].to_numpy(dtype=float))]
    x = rows[list(inputs)].select_dtypes("number")
    x = x.loc[:, x.std(ddof=1) > 0]
    y = rows[output].astype(float)
    spearman = x.corrwith(y, method="spearman")
    z = ((x - x.mean()) / x.std(ddof=1)).to_numpy()
    zy = ((y - y.mean()) / y.std(ddof=1)).to_numpy()
    design = np.column_stack([np.ones(len(zy)), z])
    if len(zy) > design.shape[1]:
        coef, *_ = np.linalg.lstsq(design, zy, rcond=None)
        src, r2 = coef[1:], 1.0 - np.sum((zy - design @ coef) ** 2) / np.sum(zy ** 2)
    else:                                # fewer runs than coefficients: no regression
        src, r2 = np.full(z.shape[1], np.nan), np.nan
    table = pd.DataFrame({"spearman": spearman, "src": src}, index=x.columns)
    order = table["spearman"].abs().sort_values(ascending=False, kind="stable").index
    return Sensitivity(output, table.loc[order], float(r2), int(len(zy)))
