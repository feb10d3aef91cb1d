"""Empirical contours beside the Gaussian ellipses of the insertion scatter: on a Gaussian cloud
the ellipses hold their nominal shares and the empirical regions match the analytic ones; on an
L-shaped cloud (a periapsis that cannot exceed the insertion altitude, as in B1) the ellipses are
detectably off and the guidance says to read the empirical regions; few, degenerate and
non-finite inputs give notes, not exceptions; the report and the figure show all of it."""
import html
import json
import math
import re

import numpy as np
import pandas as pd
import pytest
from matplotlib.path import Path as MplPath
from scipy import stats as st

from bellerophon.analysis import dispersion
from bellerophon.figures import campaign
from bellerophon.report import build
from synthetic import make_campaign_dir

MEAN = np.array([340.0, 760.0])
COV = np.array([[400.0, 270.0], [270.0, 900.0]])         # km²: σ 20 and 30 km, correlation 0.45


def _normal(n, seed):
    return np.random.default_rng(seed).multivariate_normal(MEAN, COV, n).T


def _l_cloud(n, seed, ceiling=740.0):
    """Orbits inserted horizontally at an altitude near `ceiling`: faster than circular, the
    insertion point is the periapsis and the apoapsis is higher; slower, it is the apoapsis and the
    periapsis is lower. The periapsis never exceeds the insertion altitude: an L-shaped cloud."""
    rng = np.random.default_rng(seed)
    h = ceiling + 6.0 * rng.standard_normal(n)
    dv = rng.normal(0.6, 1.0, n)
    return np.where(dv > 0, h, h + 110.0 * dv), np.where(dv > 0, h + 220.0 * dv, h)


def _ellipse_area(p, cov):
    """Area of the region holding probability p of a bivariate normal: π χ²₂(p) √det Σ."""
    return math.pi * st.chi2.ppf(p, 2) * math.sqrt(np.linalg.det(cov))


@pytest.fixture(scope="module")
def normal():
    x, y = _normal(5000, 11)
    return x, y, dispersion.gaussian_coverage(x, y), dispersion.empirical_regions(x, y)


@pytest.fixture(scope="module")
def l_shaped():
    x, y = _l_cloud(2000, 7)
    return x, y, dispersion.gaussian_coverage(x, y), dispersion.empirical_regions(x, y)


def test_gaussian_cloud_ellipses_hold_their_nominal_share(normal):
    x, y, coverage, regions = normal
    assert [c.n_sigma for c in coverage] == [1.0, 2.0, 3.0]
    for c, nominal in zip(coverage, (0.682689, 0.954500, 0.997300)):
        assert c.nominal == pytest.approx(nominal, abs=1e-6) and c.n == 5000
        assert abs(c.coverage - nominal) <= 3 * math.sqrt(nominal * (1 - nominal) / 5000)
        # the stated range is the binomial 3σ range of the count inside, and it holds the coverage
        lo, hi = st.binom.interval(math.erf(3 / math.sqrt(2)), 5000, nominal)
        assert (c.low, c.high) == (lo / 5000, hi / 5000) and c.consistent
        # coverage counted independently: Mahalanobis distance against the chi-square radius
        d = np.column_stack([x, y]) - [x.mean(), y.mean()]
        m2 = np.sum(d @ np.linalg.inv(np.cov(x, y)) * d, axis=1)
        assert c.coverage == np.mean(m2 <= st.chi2.ppf(nominal, 2) * (1 + 1e-12))
    guidance = dispersion.contour_guidance(coverage, regions)
    assert "consistent with a Gaussian; trust the ellipses" in guidance


def test_gaussian_cloud_empirical_90_region_matches_the_analytic_one(normal):
    x, y, _, regions = normal
    assert not regions.note and not regions.degenerate and regions.n == 5000 and regions.dropped == 0
    assert [r.level for r in regions.regions] == [0.5, 0.9, 0.99]
    r90 = regions.regions[1]
    assert r90.coverage == pytest.approx(0.90, abs=0.02)
    assert r90.area == pytest.approx(_ellipse_area(0.9, COV), rel=0.10)
    fresh = _normal(20000, 12)                     # runs it was not drawn from
    assert np.mean(r90.contains(*fresh)) == pytest.approx(0.90, abs=0.02)
    # its shape is the analytic ellipse's: well inside it is in, well outside it is out
    d = fresh.T - MEAN
    m2 = np.sum(d @ np.linalg.inv(COV) * d, axis=1) / st.chi2.ppf(0.9, 2)
    inside = r90.contains(*fresh)
    assert inside[m2 < 0.7].all() and not inside[m2 > 1.4].any()
    for r in regions.regions:
        assert r.coverage == pytest.approx(r.level, abs=0.02)
        assert r.area == pytest.approx(_ellipse_area(r.level, COV), rel=0.15)
    # a Gaussian sample keeps (close to) Scott's bandwidth: σ √(det-normalised) n^(-1/6)
    assert regions.scott_multiple >= 0.7
    assert regions.bandwidth[0] == pytest.approx(regions.scott_multiple * 5000 ** (-1 / 6) * np.std(x, ddof=1))


def test_region_boundary_agrees_with_matplotlib_and_its_area_with_counting(normal):
    x, y, _, regions = normal
    r = regions.regions[2]
    verts = np.concatenate([np.vstack([ring, ring[:1]]) for ring in r.rings])
    codes = np.concatenate([[MplPath.MOVETO] + [MplPath.LINETO] * len(ring) for ring in r.rings])
    probe = np.random.default_rng(5).uniform([200, 550], [480, 970], (20000, 2))
    assert np.array_equal(r.contains(probe[:, 0], probe[:, 1]), MplPath(verts, codes).contains_points(probe))
    box = 280 * 420
    assert r.area == pytest.approx(box * np.mean(r.contains(probe[:, 0], probe[:, 1])), rel=0.03)


def test_holes_count_as_outside():
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    hole = np.array([[1.0, 1.0], [1.0, 3.0], [3.0, 3.0], [3.0, 1.0]])          # clockwise
    region = dispersion.Region(0.9, 1.0, 12.0, (square, hole))
    assert list(region.contains([0.5, 2.0, 3.5, 5.0], [0.5, 2.0, 2.0, 2.0])) == [True, False, True, False]
    assert dispersion._ring_area(square) + dispersion._ring_area(hole) == pytest.approx(12.0)


def test_l_shaped_cloud_is_detected_and_the_empirical_regions_are_to_be_trusted(l_shaped):
    x, y, coverage, regions = l_shaped
    three = coverage[2]
    assert three.n_sigma == 3.0 and not three.consistent
    assert three.coverage < three.low                     # the ellipse misses the arms' ends
    guidance = dispersion.contour_guidance(coverage, regions)
    assert "the cloud is not Gaussian; trust the empirical regions" in guidance
    assert "read the empirical 99 % region" in guidance
    assert f"{100 * dispersion.least_consistent(coverage).coverage:.1f} %" in guidance
    # the regions hold their share of runs they were not drawn from ...
    fresh = _l_cloud(20000, 8)
    for r in regions.regions:
        assert np.mean(r.contains(*fresh)) == pytest.approx(r.level, abs=0.03)
    # ... in far less area than the ellipse of the same probability, and they respect the
    # periapsis ceiling to within the kernel's blur, where the 3σ ellipse overshoots it
    cov = np.cov(x, y)
    for r in regions.regions:
        assert r.area < 0.4 * _ellipse_area(r.level, cov)
    reach = max(ring[:, 0].max() for ring in regions.regions[2].rings)
    assert reach - x.max() < 2 * regions.bandwidth[0]
    e3 = dispersion.covariance_ellipses(x, y, [3.0])[0]
    c, s = math.cos(math.radians(e3.angle_deg)), math.sin(math.radians(e3.angle_deg))
    assert e3.center[0] + math.hypot(e3.semi_axes[0] * c, e3.semi_axes[1] * s) > x.max() + 50
    assert regions.scott_multiple < 0.7                  # the cross-validation sharpened the kernel


def test_non_finite_rows_are_dropped():
    x, y = _normal(200, 3)
    xb, yb = np.append(x, [np.nan, 1.0, np.inf, -np.inf]), np.append(y, [2.0, np.nan, 5.0, np.nan])
    clean, dirty = dispersion.empirical_regions(x, y), dispersion.empirical_regions(xb, yb)
    assert dirty.dropped == 4 and dirty.n == 200 and clean.dropped == 0
    assert [r.coverage for r in dirty.regions] == [r.coverage for r in clean.regions]
    assert [r.area for r in dirty.regions] == pytest.approx([r.area for r in clean.regions])
    assert dispersion.gaussian_coverage(xb, yb) == dispersion.gaussian_coverage(x, y)


@pytest.mark.parametrize("x, y, words", [
    (np.full(100, 700.0), np.full(100, 900.0), "all equal"),
    (np.linspace(600, 750, 100), 2 * np.linspace(600, 750, 100) - 300, "on a line"),
    (np.full(100, 700.0), np.linspace(720, 1300, 100), "x is the same in every run"),
    (np.linspace(300, 750, 100), np.full(100, 760.0), "y is the same in every run"),
])
def test_a_degenerate_cloud_gives_a_note(x, y, words):
    regions = dispersion.empirical_regions(x, y)
    assert regions.regions == () and regions.degenerate and words in regions.note
    coverage = dispersion.gaussian_coverage(x, y)
    assert len(coverage) == 3
    guidance = dispersion.contour_guidance(coverage, regions)
    assert guidance.startswith("The cloud is degenerate") and words in guidance
    runs = pd.DataFrame({"run_id": np.arange(1, 101), "periapsis_alt_km": x, "apoapsis_alt_km": y,
                         "status": "orbit", "success": True})
    ax = campaign.insertion_scatter_figure(runs, 300.0).axes[0]
    assert any(words in t.get_text() for t in ax.texts)
    assert "no spread to contour" in ax.get_title()


def test_few_runs_skip_the_density_estimate_with_a_note():
    x, y = _normal(20, 4)
    regions = dispersion.empirical_regions(x, y)
    assert regions.regions == () and not regions.degenerate and "only 20 runs" in regions.note
    assert math.isnan(regions.bandwidth[0]) and math.isnan(regions.scott_multiple)
    assert len(dispersion.gaussian_coverage(x, y)) == 3
    assert dispersion.gaussian_coverage(x[:2], y[:2]) == []
    assert "Fewer than 3" in dispersion.contour_guidance([], dispersion.empirical_regions(x[:2], y[:2]))
    off = dispersion.GaussianCoverage(3.0, 0.9973, 0.90, 0.95, 1.0, 20)
    assert "too few for a density estimate" in dispersion.contour_guidance([off], regions)


def test_scatter_draws_dashed_ellipses_and_solid_labelled_regions(l_shaped):
    x, y, coverage, regions = l_shaped
    runs = pd.DataFrame({"run_id": np.arange(len(x) + 1), "periapsis_alt_km": np.append(740.0, x),
                         "apoapsis_alt_km": np.append(760.0, y), "status": "orbit", "success": True})
    fig = campaign.insertion_scatter_figure(runs, 300.0)
    ax = fig.axes[0]
    ellipses = [p for p in ax.patches if "Gaussian ellipse" in p.get_label()]
    drawn = [p for p in ax.patches if p.get_label().startswith("empirical")]
    assert len(ellipses) == 3 and all(p.get_linestyle() == "--" for p in ellipses)
    assert len(drawn) == 3 and all(p.get_linestyle() == "-" for p in drawn)
    for patch, r in zip(drawn, regions.regions):
        assert f"empirical {100 * r.level:g} % region (holds {100 * r.coverage:.1f} %)" == patch.get_label()
    for patch, c in zip(ellipses, coverage):
        assert f"holds {100 * c.coverage:.1f} %" in patch.get_label()
    assert "read the solid empirical regions" in ax.get_title()
    legend = [t.get_text() for t in fig.legends[0].get_texts()]
    assert len(legend) == 3 + 3 + 2 + 2 and "requirement: periapsis ≥ 300 km" in legend
    assert ax.get_xlabel() == "periapsis altitude [km]" and ax.get_ylabel() == "apoapsis altitude [km]"


def _contour_numbers(text):
    """The report's quoted numbers (data-q spans) of the ellipses and regions, each quoted once."""
    found = re.findall(r'<span data-q="((?:ellipse|region):[^"]*)" data-value="([^"]*)">', text)
    assert len({k for k, _ in found}) == len(found)
    return {k: json.loads(html.unescape(v)) for k, v in found}


def test_report_prints_the_coverage_table_and_guidance(tmp_path):
    run_dir = tmp_path / "mc"
    runs = make_campaign_dir(run_dir, n=400, history_runs=0)
    html_path = build.build_report(run_dir)
    text = html_path.read_text(encoding="utf-8")
    numbers = _contour_numbers(text)
    orbit = runs[(runs.run_id != 0) & (runs.status == "orbit")]
    hp, ha = orbit.periapsis_alt_km.to_numpy(), orbit.apoapsis_alt_km.to_numpy()
    assert "<h3>Gaussian ellipses or empirical regions?</h3>" in text
    for c in dispersion.gaussian_coverage(hp, ha):
        key = f"ellipse:{c.n_sigma:g}"
        assert (numbers[f"{key}:probability"], numbers[f"{key}:coverage"]) == (c.nominal, c.coverage)
        assert (numbers[f"{key}:gaussian_low"], numbers[f"{key}:gaussian_high"]) == (c.low, c.high)
    for r in dispersion.empirical_regions(hp, ha).regions:
        key = f"region:{100 * r.level:g}"
        assert numbers[f"{key}:level"] == r.level and numbers[f"{key}:coverage"] == pytest.approx(r.coverage)
        assert numbers[f"{key}:area_km2"] == pytest.approx(r.area)
    # the synthetic campaign's outputs are linear in normal inputs: a Gaussian cloud
    assert "<strong>Which to read:</strong> Every Gaussian ellipse holds its nominal share" in text

    # the same campaign with B1's L-shaped insertion cloud: the report says to read the regions
    hp_l, ha_l = _l_cloud(len(runs), 21)
    table = pd.read_parquet(run_dir / "runs.parquet")
    table["periapsis_alt_km"] = np.where(table.status == "orbit", hp_l, table.periapsis_alt_km)
    table["apoapsis_alt_km"] = np.where(table.status == "orbit", ha_l, table.apoapsis_alt_km)
    table["success"] = (table.status == "orbit") & (table.periapsis_alt_km >= 300)
    table["failure_mode"] = np.where(table.success, "", np.where(table.status == "orbit", "periapsis_alt_km<300",
                                                                 table.status))
    table.to_parquet(run_dir / "runs.parquet", index=False)
    (run_dir / "runs.csv").unlink()
    text = build.build_report(run_dir, tmp_path / "l").read_text(encoding="utf-8")
    assert "the cloud is not Gaussian; trust the empirical regions" in text
    assert 'class="fail">outside</span>' in text


def test_report_with_few_runs_in_orbit_notes_the_missing_regions(tmp_path):
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=25, history_runs=0)
    text = build.build_report(run_dir).read_text(encoding="utf-8")
    assert "too few for a density estimate, so no empirical regions" in text
    assert "region:50:coverage" not in text and "ellipse:3:gaussian_low" in text
    assert "the cloud is consistent with a Gaussian; trust the ellipses (there are no empirical regions: only 23 runs" in text
