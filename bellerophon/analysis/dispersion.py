"""Dispersion regions of a two-output cloud (periapsis against apoapsis, impact east against
north): covariance ellipses, how many runs each one holds against what a Gaussian cloud would
put inside, empirical highest-density regions from a kernel density estimate, and the sentence
that says which of the two to read. Pure functions of arrays, in the unit of their inputs."""
import math
from dataclasses import dataclass

import numpy as np
from scipy import special, stats


def sigma_probability(n_sigma):
    """Probability inside ±n_sigma of a 1-D normal distribution: erf(n/√2) [-]."""
    return float(special.erf(n_sigma / math.sqrt(2.0)))


def ellipse_scale(n_sigma):
    """Mahalanobis radius of the "n σ" ellipse of a 2-D normal distribution [-].

    Convention: the n σ ellipse encloses the same probability as ±n σ in one dimension
    (68.27 %, 95.45 %, 99.73 % for n = 1, 2, 3), i.e. it is the chi-square contour with
    2 degrees of freedom at that probability: radius sqrt(χ²₂⁻¹(erf(n/√2))) = 1.515, 2.486,
    3.439. (The other common convention, radius n, encloses only 39.3 %, 86.5 %, 98.9 %.)
    """
    return float(math.sqrt(stats.chi2.ppf(sigma_probability(n_sigma), df=2)))


@dataclass(frozen=True)
class Ellipse:
    """A covariance ellipse in the plane of two outputs, in their units.

    Attributes
    ----------
    center : (2,) float
        Sample mean (x, y).
    semi_axes : (2,) float
        Semi-major and semi-minor axis lengths.
    angle_deg : float
        Angle of the major axis from the +x axis, counter-clockwise, in [-90, 90) [deg].
    n_sigma : float
        Which ellipse (see :func:`ellipse_scale` for the convention).
    coverage : float
        Fraction of the sample points inside it [-], to compare with
        :func:`sigma_probability` (a large gap means the sample is far from normal).
    """

    center: tuple
    semi_axes: tuple
    angle_deg: float
    n_sigma: float
    coverage: float


def covariance_ellipses(x, y, n_sigmas=(1.0, 2.0, 3.0)):
    """Covariance ellipses of a 2-D sample (chi-square 2-dof convention, :func:`ellipse_scale`).

    Parameters
    ----------
    x, y : array_like of float
        Sample coordinates (e.g. periapsis and apoapsis altitude [km]); at least 3 points.
    n_sigmas : sequence of float
        Which ellipses.

    Returns
    -------
    list of Ellipse
    """
    xy = np.column_stack([np.asarray(x, float), np.asarray(y, float)])
    center = xy.mean(axis=0)
    cov = np.cov(xy, rowvar=False)
    eigval, eigvec = np.linalg.eigh(cov)                  # ascending: the major axis is last
    d = xy - center
    mahalanobis2 = np.einsum("ij,jk,ik->i", d, np.linalg.pinv(cov), d)
    angle = (math.degrees(math.atan2(eigvec[1, 1], eigvec[0, 1])) + 90.0) % 180.0 - 90.0
    out = []
    for n in n_sigmas:
        k = ellipse_scale(n)
        semi = tuple(float(k * math.sqrt(max(v, 0.0))) for v in eigval[::-1])
        out.append(Ellipse(tuple(map(float, center)), semi, angle, float(n),
                           float(np.mean(mahalanobis2 <= k * k))))
    return out

EMPIRICAL_LEVELS = (0.5, 0.9, 0.99)
"""Fractions of the runs [-] whose empirical (highest-density) regions the report draws."""
EMPIRICAL_MIN_RUNS = 30
"""Fewest finite runs for which :func:`empirical_regions` estimates a density: below it a
kernel density estimate is mostly the kernel, and no region is returned [-]."""
EMPIRICAL_GRID = 201
"""Grid nodes per axis on which the kernel density is evaluated and contoured [-]."""
DEGENERATE_RATIO = 1e-9
"""A cloud whose covariance has a smallest-to-largest eigenvalue ratio (in standardised
coordinates) at most this, or whose spread along an axis is at most this share of its largest
magnitude, is degenerate: its runs lie on a line or are all equal [-]."""
COVERAGE_CONFIDENCE = sigma_probability(3.0)
"""Probability of the binomial range within which a Gaussian ellipse's sample coverage must
fall for the cloud to count as Gaussian: the 3σ (99.73 %) central range [-]."""


def _finite_xy(x, y):
    """(xy, dropped): the rows of (x, y) where both are finite, and how many were not."""
    xy = np.column_stack([np.asarray(x, float).ravel(), np.asarray(y, float).ravel()])
    keep = np.all(np.isfinite(xy), axis=1)
    return xy[keep], int(np.sum(~keep))


def _degenerate(xy):
    """Why a 2-D sample has no area ('' when it has): all equal, one coordinate constant,
    or on a line (:data:`DEGENERATE_RATIO`)."""
    spread = np.ptp(xy, axis=0)
    scale = np.maximum(np.max(np.abs(xy), axis=0), np.finfo(float).tiny)
    flat = spread <= DEGENERATE_RATIO * scale
    if flat.all():
        return "the runs are all equal (to rounding)"
    if flat.any():
        return f"{'xy'[int(np.argmax(flat))]} is the same in every run: the runs lie on a line"
    eig = np.linalg.eigvalsh(np.corrcoef(xy, rowvar=False))
    if eig[0] <= DEGENERATE_RATIO * eig[-1]:
        return "the runs lie on a line (their two coordinates are perfectly correlated)"
    return ""


@dataclass(frozen=True)
class GaussianCoverage:
    """How many runs one Gaussian covariance ellipse holds, against what it should.

    Attributes
    ----------
    n_sigma : float
        Which ellipse (:func:`ellipse_scale` convention).
    nominal : float
        Probability it encloses under a 2-D normal distribution [-]:
        :func:`sigma_probability` (68.27 %, 95.45 %, 99.73 % for 1, 2, 3σ).
    coverage : float
        Fraction of the runs inside it [-].
    low, high : float
        Central :data:`COVERAGE_CONFIDENCE` (3σ) range of that fraction for ``n`` runs drawn
        from a normal distribution: the exact binomial(n, nominal) interval divided by n [-].
    n : int
        Runs used (finite rows).
    """

    n_sigma: float
    nominal: float
    coverage: float
    low: float
    high: float
    n: int

    @property
    def consistent(self):
        """True when the coverage lies in [low, high]: the sample does not contradict a normal
        distribution at this ellipse."""
        return bool(self.low <= self.coverage <= self.high)


def gaussian_coverage(x, y, n_sigma=(1.0, 2.0, 3.0)):
    """Fraction of the runs inside each covariance ellipse, with the range a Gaussian cloud gives.

    The ellipses are :func:`covariance_ellipses`' (sample mean and covariance, chi-square 2-dof
    radius): a run is inside when its Mahalanobis distance is at most :func:`ellipse_scale`.
    For runs drawn from a bivariate normal distribution the count inside is close to
    binomial(n, p) with p = :func:`sigma_probability` (the ellipse is fitted to the same runs,
    which changes it by O(1/n)); a coverage outside the central 3σ range of that binomial says
    the cloud is not Gaussian.

    Parameters
    ----------
    x, y : array_like of float
        Sample coordinates; rows where either is not finite are dropped.
    n_sigma : float or sequence of float
        Which ellipses.

    Returns
    -------
    list of GaussianCoverage
        One per ellipse; empty when fewer than 3 rows are finite.
    """
    xy, _ = _finite_xy(x, y)
    sigmas = [float(s) for s in np.atleast_1d(n_sigma)]
    n = len(xy)
    if n < 3:
        return []
    out = []
    for e in covariance_ellipses(xy[:, 0], xy[:, 1], sigmas):
        p = sigma_probability(e.n_sigma)
        lo, hi = stats.binom.interval(COVERAGE_CONFIDENCE, n, p)
        out.append(GaussianCoverage(e.n_sigma, p, e.coverage, float(lo) / n, float(hi) / n, n))
    return out


def _inside(rings, points):
    """Even–odd ray casting: which points lie inside the region bounded by closed rings."""
    inside = np.zeros(len(points), dtype=bool)
    px, py = points[:, 0][:, None], points[:, 1][:, None]
    for ring in rings:
        a, b = ring, np.roll(ring, -1, axis=0)
        crosses = (a[:, 1] > py) != (b[:, 1] > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_cross = a[:, 0] + (py - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
        inside ^= (np.sum(crosses & (px < x_cross), axis=1) % 2).astype(bool)
    return inside


def _ring_area(ring):
    """Signed (shoelace) area of a closed ring, positive anticlockwise."""
    x, y = ring[:, 0], ring[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@dataclass(frozen=True)
class Region:
    """One empirical region: where the estimated density is at least a threshold.

    Attributes
    ----------
    level : float
        Fraction of the runs it is meant to hold [-].
    coverage : float
        Fraction of the runs inside its boundary as drawn (the contour on the grid) [-].
    area : float
        Its area, in x-unit × y-unit (km² for two altitudes in km).
    rings : tuple of numpy.ndarray
        Its boundary: closed rings, each an (m, 2) array of (x, y) vertices in data units
        (outer boundaries anticlockwise, holes clockwise); a point is inside when a ray
        from it crosses the rings an odd number of times.
    """

    level: float
    coverage: float
    area: float
    rings: tuple

    def contains(self, x, y):
        """Which of the points (x, y) lie inside the region (bool array)."""
        pts = np.column_stack([np.asarray(x, float).ravel(), np.asarray(y, float).ravel()])
        return _inside(self.rings, pts)


@dataclass(frozen=True)
class EmpiricalRegions:
    """Empirical regions of a 2-D sample (:func:`empirical_regions`).

    Attributes
    ----------
    regions : tuple of Region
        One per level, in the order asked; empty when ``note`` says why.
    n : int
        Finite rows used.
    dropped : int
        Rows dropped because x or y was not finite.
    bandwidth : tuple of float
        Standard deviation of the Gaussian kernel along x and along y, in their units (NaN
        when no density was estimated): the regions' edges are blurred over about this much.
    note : str
        '' when the regions were estimated, else why not (too few runs, or a degenerate cloud).
    degenerate : bool
        True when the cloud has no area (all equal, or on a line): no region, nor any
        ellipse, describes it.
    scott_multiple : float
        The cross-validated bandwidth as a multiple of Scott's rule [-] (NaN when no density
        was estimated): 1 for a Gaussian-looking cloud, less for a sharp-edged one.
    """

    regions: tuple
    n: int
    dropped: int
    bandwidth: tuple
    note: str = ""
    degenerate: bool = False
    scott_multiple: float = float("nan")


BANDWIDTH_FACTORS = tuple(float(f) for f in np.geomspace(0.25, 1.0, 9))
"""Candidate kernel bandwidths of :func:`empirical_regions`, as multiples of Scott's rule [-]."""


def _loo_density(kde, z):
    """The kernel density at each sample point with that point's own kernel left out."""
    n = z.shape[0]
    self_term = 1.0 / (n * 2.0 * math.pi * math.sqrt(np.linalg.det(kde.covariance)))
    return (kde(z.T) - self_term) * n / (n - 1)


def _cross_validated_kde(z):
    """Gaussian KDE of standardised points z (n, 2) whose bandwidth, a multiple
    (:data:`BANDWIDTH_FACTORS`) of Scott's, maximises the leave-one-out log-likelihood."""
    scott = z.shape[0] ** (-1.0 / 6.0)
    best = None
    for f in BANDWIDTH_FACTORS:
        kde = stats.gaussian_kde(z.T, bw_method=scott * f)
        score = float(np.mean(np.log(np.maximum(_loo_density(kde, z), 1e-300))))
        if best is None or score > best[0]:
            best = (score, kde)
    return best[1]


def empirical_regions(x, y, levels=EMPIRICAL_LEVELS, grid=EMPIRICAL_GRID):
    """Smallest regions holding given fractions of a 2-D sample: highest-density regions (HDR).

    Method (Hyndman, R. J., 1996, "Computing and graphing highest density regions", *The
    American Statistician* 50(2), 120–126): estimate the density f; the region holding a
    fraction p is {z : f(z) ≥ f_p}, where f_p is the (1 − p) quantile of f evaluated at the
    sample points. For the true density this is the region of smallest area with probability
    p; unlike an ellipse it follows an L-shaped, skewed or multi-modal cloud, and unlike a
    convex hull (or convex-hull peeling) it need not be convex, so it does not fill the inside
    corner of an L.

    - f is a Gaussian kernel density estimate (:class:`scipy.stats.gaussian_kde`: kernel
      covariance = bandwidth factor² × sample covariance) in standardised coordinates
      ((x − mean)/σ per axis, so neither axis's unit biases the grid or the conditioning).
    - Bandwidth: Scott's rule n^(-1/6) is optimal for a normal density and oversmooths any
      other (it blurred B1's periapsis ceiling over ~30 km), so the factor is chosen by
      leave-one-out likelihood cross-validation (Silverman, B. W., 1986, *Density Estimation
      for Statistics and Data Analysis*, §3.4.4) among Scott × :data:`BANDWIDTH_FACTORS`
      (0.25 to 1): a normal sample gets Scott's, a sharp-edged one a smaller one.
    - f at the sample points is taken with each point's own kernel left out (else every value
      is raised by the same K(0)/n, and the regions come out too small).
    - The boundary is the f_p contour of f on a ``grid`` × ``grid`` mesh reaching 4 bandwidths
      beyond the sample (:mod:`contourpy`, matplotlib's contouring engine).

    Limits: the kernel still blurs sharp edges (such as a periapsis that cannot exceed the
    insertion altitude) over about one bandwidth (``bandwidth``); the 99 % region of N runs
    rests on its 0.01 N outermost runs.

    Parameters
    ----------
    x, y : array_like of float
        Sample coordinates; rows where either is not finite are dropped.
    levels : sequence of float
        Fractions in (0, 1).
    grid : int
        Grid nodes per axis.

    Returns
    -------
    EmpiricalRegions
        With a ``note`` and no regions, never an exception, when fewer than
        :data:`EMPIRICAL_MIN_RUNS` rows are finite or the cloud is degenerate.
    """
    xy, dropped = _finite_xy(x, y)
    n = len(xy)
    nan2 = (float("nan"), float("nan"))
    if n < EMPIRICAL_MIN_RUNS:
        return EmpiricalRegions((), n, dropped, nan2,
                                f"only {n} runs with finite values: fewer than {EMPIRICAL_MIN_RUNS}, "
                                "too few for a density estimate, so no empirical regions")
    why = _degenerate(xy)
    if why:
        return EmpiricalRegions((), n, dropped, nan2, f"no empirical regions: {why}", True)
    import contourpy       # matplotlib's contouring engine (a dependency of matplotlib)

    mean, sd = xy.mean(axis=0), xy.std(axis=0, ddof=1)
    z = (xy - mean) / sd
    try:
        kde = _cross_validated_kde(z)
    except np.linalg.LinAlgError:                  # singular to machine precision
        return EmpiricalRegions((), n, dropped, nan2,
                                "no empirical regions: the runs lie on a line", True)
    h = np.sqrt(np.diag(kde.covariance))           # kernel σ along each standardised axis
    axes = [np.linspace(z[:, k].min() - 4 * h[k], z[:, k].max() + 4 * h[k], grid) for k in range(2)]
    gx, gy = np.meshgrid(*axes)
    density = kde(np.vstack([gx.ravel(), gy.ravel()])).reshape(gx.shape)
    at_runs = _loo_density(kde, z)
    generator = contourpy.contour_generator(axes[0], axes[1], density, fill_type="OuterOffset")
    top = 2.0 * float(density.max()) + 1.0
    regions = []
    for p in levels:
        threshold = float(np.quantile(at_runs, 1.0 - float(p)))
        points, offsets = generator.filled(threshold, top)
        rings = tuple(mean + sd * pts[a:b] for pts, off in zip(points, offsets)
                      for a, b in zip(off[:-1], off[1:]))
        area = abs(sum(_ring_area(r) for r in rings))
        coverage = float(np.mean(_inside(rings, xy))) if rings else 0.0
        regions.append(Region(float(p), coverage, area, rings))
    return EmpiricalRegions(tuple(regions), n, dropped, tuple(float(v) for v in h * sd),
                            scott_multiple=float(kde.factor) * n ** (1.0 / 6.0))


def least_consistent(coverage):
    """The ellipse whose sample coverage lies furthest outside its Gaussian range, in units of
    the range's half-width (the first, when every one is inside its range).

    Parameters
    ----------
    coverage : list of GaussianCoverage
        Not empty.

    Returns
    -------
    GaussianCoverage
    """
    def miss(c):
        half = max(0.5 * (c.high - c.low), 0.5 / c.n)
        return max(c.low - c.coverage, c.coverage - c.high, 0.0) / half

    return max(coverage, key=miss)


def contour_guidance(coverage, regions):
    """One sentence saying whether to read the Gaussian ellipses or the empirical regions.

    Rule: when some ellipse's sample coverage lies outside the 3σ binomial range a Gaussian
    cloud of that many runs gives (:class:`GaussianCoverage`), the cloud is not Gaussian and
    the empirical regions are to be trusted (the sentence names the ellipse furthest outside,
    in units of the range, and the empirical level nearest its nominal probability); else the
    ellipses are consistent with the sample, and, being fitted from every run, steadier than
    the empirical regions' tails.

    Parameters
    ----------
    coverage : list of GaussianCoverage
        From :func:`gaussian_coverage`.
    regions : EmpiricalRegions
        From :func:`empirical_regions`, on the same sample.

    Returns
    -------
    str
    """
    if regions.degenerate:
        return (f"The cloud is degenerate ({regions.note.removeprefix('no empirical regions: ')}): "
                "neither the Gaussian ellipses nor empirical regions describe a spread; read the scatter.")
    if not coverage:
        return "Fewer than 3 runs in orbit: no ellipse, no region; read the scatter."
    worst = least_consistent(coverage)
    if worst.consistent:
        span = ", ".join(f"{c.n_sigma:g}σ {100 * c.coverage:.1f} % (nominal {100 * c.nominal:.2f} %)"
                         for c in coverage)
        return (f"Every Gaussian ellipse holds its nominal share of the {worst.n} runs to within "
                f"binomial 3σ scatter ({span}): the cloud is consistent with a Gaussian; trust the "
                + ("ellipses, which are fitted from every run and steadier in the tails than the "
                   "empirical regions." if regions.regions else
                   f"ellipses (there are no empirical regions: {regions.note})."))
    said = (f"The {worst.n_sigma:g}σ ellipse holds {100 * worst.coverage:.1f} % of the runs instead of "
            f"{100 * worst.nominal:.2f} % (a Gaussian cloud of {worst.n} runs gives "
            f"{100 * worst.low:.1f}–{100 * worst.high:.1f} %): the cloud is not Gaussian; ")
    if not regions.regions:
        return said + f"trust neither the ellipses nor a density estimate ({regions.note}); read the scatter."
    nearest = min(regions.regions, key=lambda r: abs(r.level - worst.nominal))
    return said + f"trust the empirical regions (read the empirical {100 * nearest.level:g} % region)."
