"""Impact-footprint statistics (bellerophon/analysis/footprints.py), docs/model.md §6.3.

* CEP: the closed forms σ √(2 ln 2) (circular) and Φ⁻¹(0.75) σ1 (σ2 → 0), an independent
  Cartesian quadrature for an elliptical normal, and 20 000-point Gaussian samples within 2 %.
* Tangent-plane coordinates against a meridian arc and a parallel, and against the ECEF closed form
  written out here.
* A table's footprint: centred on run 0's impact (else the mean), the runs without an impact counted.
"""
import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as st
from scipy.integrate import quad
from scipy.optimize import brentq

from bellerophon.analysis import dispersion, footprints

CIRCULAR_CEP = math.sqrt(2.0 * math.log(2.0))        # 1.17741 σ
LINE_CEP = st.norm.ppf(0.75)                          # 0.67449 σ1: the median of |x|


def cep_quadrature(s1, s2):
    """50 % radius of N(0, diag(σ1², σ2²)) by P(R) = ∫ φ(x; σ1) erf(√(R² − x²)/(σ2 √2)) dx."""
    def p(r):
        f = lambda x: st.norm.pdf(x, scale=s1) * math.erf(math.sqrt(max(r * r - x * x, 0.0)) / (s2 * math.sqrt(2)))
        return 2 * quad(f, 0.0, r, epsabs=1e-14, epsrel=1e-12, limit=200)[0]
    return brentq(lambda r: p(r) - 0.5, 1e-6, 10 * (s1 + s2), xtol=1e-13)


def rotated(s1, s2, angle):
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    return rot @ np.diag([s1 * s1, s2 * s2]) @ rot.T


# --------------------------------------------------------------------------- CEP


def test_cep_of_a_normal_distribution_against_closed_forms_and_a_quadrature():
    assert footprints.cep_gaussian(np.diag([4.0, 4.0])) == pytest.approx(2.0 * CIRCULAR_CEP, rel=1e-12)
    assert footprints.cep_gaussian(np.diag([9.0, 0.0])) == pytest.approx(3.0 * LINE_CEP, rel=1e-12)
    assert footprints.cep_gaussian(rotated(3.0, 1e-7, 0.3)) == pytest.approx(3.0 * LINE_CEP, rel=1e-9)
    for s1, s2 in ((3.0, 1.0), (5.0, 0.5), (1.0, 0.99)):
        assert footprints.cep_gaussian(rotated(s1, s2, 0.7)) == pytest.approx(cep_quadrature(s1, s2), rel=1e-9)
    # the circular closed form P(R) = 1 − exp(−R²/2σ²) at several radii
    for r in (0.1, 1.0, 2.5):
        assert footprints.circle_probability(r, np.eye(2)) == pytest.approx(1.0 - math.exp(-0.5 * r * r), rel=1e-13)
    # the 0.5887 (σ1 + σ2) approximation is what the integral is not: 2.2 % off at σ2/σ1 = 1/3
    assert abs(0.5887 * 4.0 / footprints.cep_gaussian(np.diag([9.0, 1.0])) - 1.0) > 0.02


@pytest.mark.parametrize("s1, s2, angle, exact", [
    (2.0, 2.0, 0.0, 2.0 * CIRCULAR_CEP),
    (3.0, 1.0, 0.5, None),                 # elliptical: the quadrature
    (4.0, 1e-3, -1.0, 4.0 * LINE_CEP),     # nearly a line
])
def test_cep_of_a_known_gaussian_sample_within_2_percent(s1, s2, angle, exact):
    exact = exact if exact is not None else cep_quadrature(s1, s2)
    rng = np.random.default_rng(20)
    xy = rng.multivariate_normal([30.0, -12.0], rotated(s1, s2, angle), size=20000)
    assert footprints.cep_sample(xy[:, 0], xy[:, 1]) == pytest.approx(exact, rel=0.02)
    assert footprints.cep_gaussian(np.cov(xy.T)) == pytest.approx(exact, rel=0.02)
    # and the sample CEP is the median: half the points inside, about the mean
    r = np.hypot(xy[:, 0] - xy[:, 0].mean(), xy[:, 1] - xy[:, 1].mean())
    assert np.mean(r <= footprints.cep_sample(xy[:, 0], xy[:, 1])) == pytest.approx(0.5, abs=1e-4)


def test_local_east_north_against_a_meridian_arc_and_a_parallel():
    lat0, lon0 = 28.3, -74.6
    a, e2 = 6378137.0, 6.69437999014e-3
    s = math.sin(math.radians(lat0))
    meridian = a * (1 - e2) / (1 - e2 * s * s) ** 1.5          # M(φ)
    normal = a / math.sqrt(1 - e2 * s * s)                    # N(φ)
    dlat = math.degrees(10e3 / meridian)                      # 10 km north along the meridian
    e, n = footprints.local_east_north_km([lat0 + dlat, lat0], [lon0, lon0], lat0, lon0)
    assert e == pytest.approx([0.0, 0.0], abs=1e-9) and n[1] == 0.0
    assert n[0] == pytest.approx(10.0, abs=1e-4)              # chord vs arc: 10 km³/(6 M²) ~ 4e-6 km
    dlon = math.degrees(10e3 / (normal * math.cos(math.radians(lat0))))   # 10 km east along the parallel
    e, n = footprints.local_east_north_km([lat0], [lon0 + dlon], lat0, lon0)
    assert e[0] == pytest.approx(10.0, abs=1e-4) and abs(n[0]) < 0.01   # the parallel curves north-down


def test_footprint_of_a_table_centres_on_the_nominal_and_counts_the_missing():
    rng = np.random.default_rng(4)
    n = 500
    east, north = rng.normal(5.0, 3.0, n), rng.normal(-2.0, 1.0, n)
    lat0, lon0 = 28.3, -74.6
    lat = lat0 + np.degrees(north / 6371.0)
    lon = lon0 + np.degrees(east / (6371.0 * math.cos(math.radians(lat0))))
    lat[0], lon[0] = lat0, lon0                               # run 0 at the nominal point
    lat[7] = lon[7] = np.nan                                  # a run without an impact
    runs = pd.DataFrame({"run_id": np.arange(n), "impact_lat_stage1_deg": lat, "impact_lon_stage1_deg": lon})
    fp = footprints.impact_footprint(runs, "stage1")
    assert (fp.reference, fp.lat0_deg, fp.lon0_deg) == ("nominal", lat0, lon0)
    assert fp.n == n - 2 and fp.missing == 1 and 0 not in fp.run_id and 7 not in fp.run_id
    assert fp.mean_km == pytest.approx((5.0, -2.0), abs=0.3)
    assert [e.n_sigma for e in fp.ellipses] == [1.0, 2.0, 3.0]
    assert fp.ellipses[0].semi_axes == pytest.approx((dispersion.ellipse_scale(1) * 3.0, dispersion.ellipse_scale(1)),
                                                     rel=0.1)
    assert fp.cep_gaussian_km == pytest.approx(cep_quadrature(3.0, 1.0), rel=0.05)
    # no run 0: centred on the mean impact
    fp = footprints.impact_footprint(runs[runs.run_id != 0], "stage1")
    assert fp.reference == "mean" and fp.mean_km == pytest.approx((0.0, 0.0), abs=1e-3)
    assert footprints.impact_footprint(runs.head(3), "stage1") is None          # two dispersed impacts
    assert footprints.impact_footprint(runs, "stage2") is None                  # no such columns


def test_local_east_north_against_the_ecef_closed_form():
    """The tangent-plane offsets of core/earth's conversions against the WGS84 closed form written
    out with numpy, to well under a millimetre across a 600 km cloud."""
    a, e2 = 6378137.0, 6.69437999014e-3

    def ecef(lat, lon):
        n = a / np.sqrt(1.0 - e2 * np.sin(lat) ** 2)
        return np.stack([n * np.cos(lat) * np.cos(lon), n * np.cos(lat) * np.sin(lon),
                         n * (1.0 - e2) * np.sin(lat)], axis=-1)
    rng = np.random.default_rng(2)
    lat0, lon0 = -33.9, 151.2
    lat, lon = lat0 + rng.normal(0.0, 2.0, 200), lon0 + rng.normal(0.0, 2.0, 200)
    p0, q0 = math.radians(lat0), math.radians(lon0)
    d = ecef(np.radians(lat), np.radians(lon)) - ecef(np.float64(p0), np.float64(q0))
    east = d @ [-math.sin(q0), math.cos(q0), 0.0] / 1e3
    north = d @ [-math.sin(p0) * math.cos(q0), -math.sin(p0) * math.sin(q0), math.cos(p0)] / 1e3
    e, n = footprints.local_east_north_km(lat, lon, lat0, lon0)
    assert np.abs(e - east).max() < 1e-6 and np.abs(n - north).max() < 1e-6      # km
