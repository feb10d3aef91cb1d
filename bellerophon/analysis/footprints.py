"""Impact footprints of the spent bodies over a campaign: impact points in local east/north km
about a reference impact (WGS84, through :mod:`bellerophon.core.earth`), circular error probable
from the sample and from the fitted bivariate normal, covariance ellipses."""
import math
from dataclasses import dataclass

import numpy as np

from bellerophon.analysis.dispersion import covariance_ellipses
from bellerophon.core import earth


CEP_PROBABILITY = 0.5
"""Probability inside the circular error probable [-]."""


def local_east_north_km(lat_deg, lon_deg, lat0_deg, lon0_deg):
    """East and north [km] of surface points from a reference surface point, WGS84.

    The points (geodetic latitude, longitude [deg], height 0) are taken to ECEF
    (:func:`bellerophon.core.earth.geodetic_to_ecef`, docs/model.md §2.2) and their offsets from
    the reference rotated into its local east and north axes (the rows of
    :func:`bellerophon.core.earth.dcm_ecef2ned`, §2.4): the tangent-plane projection, whose horizontal
    distances are within d³/(6 R²) of the ellipsoid's (4 m at 100 km).

    Parameters
    ----------
    lat_deg, lon_deg : array_like of float
        The points [deg].
    lat0_deg, lon0_deg : float
        The reference point [deg].

    Returns
    -------
    (east_km, north_km) : two numpy arrays
    """
    lat0, lon0 = math.radians(lat0_deg), math.radians(lon0_deg)
    lat, lon = np.radians(np.ravel(np.asarray(lat_deg, float))), np.radians(np.ravel(np.asarray(lon_deg, float)))
    d = (np.array([earth.geodetic_to_ecef(a, b, 0.0) for a, b in zip(lat, lon)]).reshape(-1, 3)
         - earth.geodetic_to_ecef(lat0, lon0, 0.0))
    north, east, _ = np.array(earth.dcm_ecef2ned(lat0, lon0))
    return d @ east / 1e3, d @ north / 1e3


def cep_sample(x, y):
    """Sample circular error probable: the median distance of the points from their mean.

    Parameters
    ----------
    x, y : array_like of float
        Point coordinates (e.g. east and north [km]); at least one point.

    Returns
    -------
    float
        In the unit of x and y.
    """
    x, y = np.asarray(x, float), np.asarray(y, float)
    return float(np.median(np.hypot(x - x.mean(), y - y.mean())))


def circle_probability(radius, cov, nodes=256):
    """Probability that a bivariate normal point lies within ``radius`` of its mean.

    With the principal standard deviations σ1, σ2 (from the eigenvalues of ``cov``), the radial
    integral in polar coordinates is done in closed form and the angle substituted by
    tan θ = (σ2/σ1) tan φ, which leaves one smooth periodic integral:

        P(R) = 1 − (1/π) ∫₀^π exp(−R² / (2 (σ1² cos²φ + σ2² sin²φ))) dφ,

    evaluated by the trapezoidal rule on ``nodes`` points (geometric convergence: 256 nodes give
    1e-15 for every σ2/σ1, including 0, where P = erf(R/(σ1 √2))).

    Parameters
    ----------
    radius : float
        R, in the unit of √cov.
    cov : (2, 2) array_like
        Covariance matrix.
    nodes : int
        Trapezoid nodes over [0, π).

    Returns
    -------
    float
    """
    var = np.clip(np.linalg.eigvalsh(np.asarray(cov, float)), 0.0, None)
    if var[1] == 0.0:
        return 1.0
    phi = math.pi * np.arange(nodes) / nodes
    with np.errstate(divide="ignore"):
        e = np.exp(-0.5 * radius * radius / (var[1] * np.cos(phi) ** 2 + var[0] * np.sin(phi) ** 2))
    return float(1.0 - e.mean())


def cep_gaussian(cov, probability=CEP_PROBABILITY):
    """Circular error probable of a bivariate normal distribution: the radius of the circle about
    its mean that holds ``probability`` of it, by root finding (brentq, to 1e-12 relative) on
    :func:`circle_probability` (numerical integration, not the 0.5887 (σ1 + σ2) approximation).
    Closed forms it meets: σ √(2 ln 2) = 1.1774 σ for a circular distribution, 0.6745 σ1 for
    σ2 → 0.

    Parameters
    ----------
    cov : (2, 2) array_like
        Covariance matrix.
    probability : float
        In (0, 1).

    Returns
    -------
    float
        In the unit of √cov.
    """
    from scipy.optimize import brentq

    var = np.clip(np.linalg.eigvalsh(np.asarray(cov, float)), 0.0, None)
    hi = 10.0 * math.sqrt(var.sum())
    if hi == 0.0:
        return 0.0
    return float(brentq(lambda r: circle_probability(r, cov) - probability, 0.0, hi, xtol=1e-14 * hi, rtol=1e-12))


@dataclass(frozen=True)
class Footprint:
    """Where one spent body lands over a campaign, in local east/north km about a reference.

    Attributes
    ----------
    body : str
        ``stage1``, ``stage2``, ... or ``fairing`` (the summary's ``impact_*_<body>_*`` columns).
    reference : str
        ``nominal`` (run 0's impact) or ``mean`` (no run 0 impact: the impacts' mean latitude
        and circular-mean longitude).
    lat0_deg, lon0_deg : float
        The reference point [deg]; the local axes are its east and north.
    run_id : numpy.ndarray
        The dispersed runs with an impact.
    east_km, north_km : numpy.ndarray
        Their impact points [km].
    missing : int
        Dispersed runs without an impact (the body stays up, never separates, or the run errored).
    mean_km : (float, float)
        Mean impact point (east, north) [km].
    cep_sample_km : float
        Median distance of the impacts from their mean (:func:`cep_sample`) [km].
    cep_gaussian_km : float
        Radius about the mean holding 50 % of the fitted bivariate normal (:func:`cep_gaussian`) [km].
    ellipses : list of Ellipse
        1σ/2σ/3σ covariance ellipses (:func:`covariance_ellipses`, chi-square 2-dof convention) [km].
    """

    body: str
    reference: str
    lat0_deg: float
    lon0_deg: float
    run_id: np.ndarray
    east_km: np.ndarray
    north_km: np.ndarray
    missing: int
    mean_km: tuple
    cep_sample_km: float
    cep_gaussian_km: float
    ellipses: list

    @property
    def n(self):
        """Dispersed runs with an impact."""
        return int(self.east_km.size)


def impact_footprint(runs, body, n_sigmas=(1.0, 2.0, 3.0)):
    """The impact footprint of one spent body over the dispersed runs (run_id ≥ 1).

    Parameters
    ----------
    runs : pandas.DataFrame
        One row per run, with ``run_id`` and ``impact_lat_<body>_deg``, ``impact_lon_<body>_deg``.
    body : str
        ``stage1``, ..., ``fairing``.
    n_sigmas : sequence of float
        Which ellipses.

    Returns
    -------
    Footprint or None
        None when the columns are absent or fewer than 3 dispersed runs have a finite impact
        point. The local frame is centred on run 0's impact when it has one, else on the mean.
    """
    lat_c, lon_c = f"impact_lat_{body}_deg", f"impact_lon_{body}_deg"
    if lat_c not in runs.columns or lon_c not in runs.columns:
        return None
    lat, lon = runs[lat_c].to_numpy(dtype=float), runs[lon_c].to_numpy(dtype=float)
    rid = runs["run_id"].to_numpy()
    ok = np.isfinite(lat) & np.isfinite(lon)
    dispersed = rid != 0
    use = ok & dispersed
    if use.sum() < 3:
        return None
    nominal = ok & ~dispersed
    if nominal.any():
        lat0, lon0, reference = float(lat[nominal][0]), float(lon[nominal][0]), "nominal"
    else:                                   # the mean latitude and (circular) mean longitude
        lam = np.radians(lon[use])
        lat0 = float(lat[use].mean())
        lon0 = math.degrees(math.atan2(np.sin(lam).mean(), np.cos(lam).mean()))
        reference = "mean"
    east, north = local_east_north_km(lat[use], lon[use], lat0, lon0)
    cov = np.cov(np.column_stack([east, north]), rowvar=False)
    return Footprint(body, reference, lat0, lon0, rid[use], east, north, int(np.sum(dispersed & ~ok)),
                     (float(east.mean()), float(north.mean())), cep_sample(east, north), cep_gaussian(cov),
                     covariance_ellipses(east, north, n_sigmas))
