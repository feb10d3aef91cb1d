"""`bellerophon report`: every figure is in report.html and every number it quotes is the one
computed here, independently, from the runs table (scipy's binomtest, closed forms, plain OLS).
"""
import base64
import errno
import json
import math
import os
from html.parser import HTMLParser

import numpy as np
import pandas as pd
import pytest
from scipy import stats as st

from bellerophon.analysis import bands, dispersion, failures, sensitivity
from bellerophon.report import build, reader
from bellerophon.cli import main
from bellerophon.errors import InputError

from synthetic import INPUTS, make_campaign_dir


class _ReportParser(HTMLParser):
    """Collects quoted numbers (data-q spans), figure ids with their image data, and links."""

    def __init__(self):
        super().__init__()
        self.numbers, self.figures, self.external = {}, {}, []
        self._key, self._text, self._figure = None, "", None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "span" and "data-q" in a:
            self._key, self._text = a["data-q"], ""
            assert self._key not in self.numbers, f"{self._key} quoted twice"
            self.numbers[self._key] = [json.loads(a["data-value"]), None]
        elif tag == "figure":
            self._figure = a["id"]
        elif tag == "img":
            self.figures[self._figure] = a["src"]
        for name in ("href", "src"):
            if name in a and not a[name].startswith("data:"):
                self.external.append(a[name])
        if tag in ("script", "link"):
            self.external.append(tag)

    def handle_data(self, data):
        if self._key is not None:
            self._text += data

    def handle_endtag(self, tag):
        if tag == "span" and self._key is not None:
            self.numbers[self._key][1] = self._text
            self._key = None


def _parse(path):
    parser = _ReportParser()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("campaign")
    make_campaign_dir(run_dir)
    html_path = build.build_report(run_dir)
    return run_dir, html_path, _parse(html_path)


def _runs_needed(p, c, failures):
    """Smallest N with P(at most `failures` failures in N runs) <= 1 - c, by brute force."""
    n = np.arange(failures + 1, 100_000)
    return int(n[np.argmax(st.binom.cdf(failures, n, 1 - p) <= 1 - c)])


def _expected(run_dir):
    """Every number the report should quote, computed independently from the files."""
    runs = pd.read_parquet(run_dir / "runs.parquet").sort_values("run_id")
    req = json.loads((run_dir / "manifest.json").read_text())["campaign"]["requirement"]
    p, c = req["success_ratio"], req["confidence_ratio"]
    d = runs[runs["run_id"] != 0]
    n, k = len(d), int(d["success"].sum())
    e = {"requirement:min:periapsis_alt_km": req["min"]["periapsis_alt_km"],
         "requirement:success_ratio": p, "requirement:confidence_ratio": c,
         "n_runs": n, "n_success": k, "success_rate": k / n,
         "runs_needed": math.ceil(math.log(1 - c) / math.log(p)),
         "runs_needed_observed": _runs_needed(p, c, n - k)}
    ci = st.binomtest(k, n).proportion_ci(0.95, method="exact")
    e["success_ci_low"], e["success_ci_high"] = ci.low, ci.high
    e["success_lower_bound"] = st.binomtest(k, n, alternative="greater").proportion_ci(c, method="exact").low
    nominal = runs[runs["run_id"] == 0].iloc[0]
    e["nominal:periapsis_alt_km"], e["nominal:apoapsis_alt_km"] = nominal["periapsis_alt_km"], nominal["apoapsis_alt_km"]

    failed = d[d["failure_mode"] != ""]
    for mode, g in failed.groupby("failure_mode"):
        e[f"failures:{mode}:count"], e[f"failures:{mode}:fraction"] = len(g), len(g) / n
        for i, rid in enumerate(sorted(g["run_id"])[:5]):
            e[f"failures:{mode}:run_id:{i}"] = rid

    orbit = d[d["status"] == "orbit"]
    e["orbit_n"] = len(orbit)
    for col in build.histogram_columns(orbit):
        v = orbit[col][np.isfinite(orbit[col])]
        for key, val in [("n", len(v)), ("mean", v.mean()), ("std", v.std(ddof=1)), ("min", v.min()),
                         ("p1", v.quantile(0.01)), ("p50", v.median()), ("p99", v.quantile(0.99)),
                         ("max", v.max())]:
            e[f"stat:{col}:{key}"] = val

    xy = orbit[["periapsis_alt_km", "apoapsis_alt_km"]].to_numpy()
    cov = np.cov(xy.T)
    lam = np.sort(np.linalg.eigvalsh(cov))[::-1]
    dev = xy - xy.mean(axis=0)
    m2 = np.sum(dev * np.linalg.solve(cov, dev.T).T, axis=1)
    e["ellipse_n"] = len(orbit)
    for ns in (1, 2, 3):
        prob = math.erf(ns / math.sqrt(2))
        r = math.sqrt(-2 * math.log(1 - prob))          # chi-square 2-dof quantile, closed form
        e[f"ellipse:{ns}:probability"] = prob
        e[f"ellipse:{ns}:semi_major_km"], e[f"ellipse:{ns}:semi_minor_km"] = r * np.sqrt(lam)
        e[f"ellipse:{ns}:angle_deg"] = math.degrees(0.5 * math.atan2(2 * cov[0, 1], cov[0, 0] - cov[1, 1]))
        e[f"ellipse:{ns}:coverage"] = np.mean(m2 <= r * r)
        e[f"ellipse:{ns}:area_km2"] = math.pi * r * r * math.sqrt(lam[0] * lam[1])
        inside = st.binom(len(orbit), prob)                # the count inside, for a Gaussian cloud
        e[f"ellipse:{ns}:gaussian_low"] = inside.ppf(0.5 * (1 - math.erf(3 / math.sqrt(2)))) / len(orbit)
        e[f"ellipse:{ns}:gaussian_high"] = inside.isf(0.5 * (1 - math.erf(3 / math.sqrt(2)))) / len(orbit)
    # the empirical regions' numbers are those dispersion.empirical_regions gives (checked on
    # known clouds in tests/analysis/test_contours.py)
    regions = dispersion.empirical_regions(xy[:, 0], xy[:, 1])
    e["region:scott_multiple"] = regions.scott_multiple
    e["region:bandwidth:periapsis_km"], e["region:bandwidth:apoapsis_km"] = regions.bandwidth
    for region in regions.regions:
        key = f"region:{100 * region.level:g}"
        e[f"{key}:level"], e[f"{key}:coverage"], e[f"{key}:area_km2"] = region.level, region.coverage, region.area

    y = orbit["periapsis_alt_km"].to_numpy()
    x = orbit[list(INPUTS)].to_numpy()
    design = np.column_stack([np.ones(len(y)), x])
    beta = np.linalg.lstsq(design, y, rcond=None)[0]
    e["sens:n"] = len(y)
    e["sens:r2"] = 1 - np.sum((y - design @ beta) ** 2) / np.sum((y - y.mean()) ** 2)
    for j, name in enumerate(INPUTS):
        e[f"sens:{name}:spearman"] = st.spearmanr(x[:, j], y).statistic
        e[f"sens:{name}:src"] = beta[j + 1] * x[:, j].std(ddof=1) / y.std(ddof=1)

    for body in ("stage1", "stage2", "fairing"):
        e.update(_expected_footprint(runs, body))

    worst = d.sort_values(["periapsis_alt_km", "run_id"], na_position="first").head(10)
    for rank, (_, r) in enumerate(worst.iterrows(), start=1):
        e[f"worst:{rank}:run_id"] = r["run_id"]
        for col in ("periapsis_alt_km", "apoapsis_alt_km") + INPUTS:
            e[f"worst:{rank}:{col}"] = r[col]
    return e


def _enu_km(lat_deg, lon_deg, lat0_deg, lon0_deg):
    """East, north [km] of surface points from a reference point: WGS84 ECEF differences in the
    reference's east and north unit vectors."""
    a, f = 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)

    def ecef(lat, lon):
        n = a / np.sqrt(1 - e2 * np.sin(lat) ** 2)
        return np.array([n * np.cos(lat) * np.cos(lon), n * np.cos(lat) * np.sin(lon), n * (1 - e2) * np.sin(lat)])
    la, lo, la0, lo0 = map(np.radians, (lat_deg, lon_deg, lat0_deg, lon0_deg))
    d = ecef(la, lo) - ecef(la0, lo0)[:, None]
    east = -np.sin(lo0) * d[0] + np.cos(lo0) * d[1]
    north = -np.sin(la0) * np.cos(lo0) * d[0] - np.sin(la0) * np.sin(lo0) * d[1] + np.cos(la0) * d[2]
    return east / 1e3, north / 1e3


def _cep_normal(cov):
    """Radius holding 50 % of a bivariate normal about its mean: in its principal axes,
    P(R) = ∫ φ(x/σ1)/σ1 erf(√(R² − x²)/(σ2 √2)) dx over |x| < R (scipy quad), solved by brentq."""
    from scipy.integrate import quad
    from scipy.optimize import brentq
    s2, s1 = np.sqrt(np.linalg.eigvalsh(cov))

    def p(r):
        inner = lambda x: st.norm.pdf(x, scale=s1) * math.erf(math.sqrt(max(r * r - x * x, 0.0)) / (s2 * math.sqrt(2)))
        return 2 * quad(inner, 0.0, r, epsabs=1e-15, epsrel=1e-13, limit=200)[0]
    return brentq(lambda r: p(r) - 0.5, 1e-9, 10 * (s1 + s2), xtol=1e-15, rtol=1e-14)


def _expected_footprint(runs, body):
    """The footprint numbers of one spent body, independently (tangent plane about run 0's impact)."""
    k = f"footprint:{body}"
    lat, lon = runs[f"impact_lat_{body}_deg"], runs[f"impact_lon_{body}_deg"]
    ok = np.isfinite(lat) & np.isfinite(lon)
    d, nominal = ok & (runs["run_id"] != 0), runs[runs["run_id"] == 0].iloc[0]
    east, north = _enu_km(lat[d].to_numpy(), lon[d].to_numpy(), nominal[lat.name], nominal[lon.name])
    xy = np.column_stack([east, north])
    cov = np.cov(xy.T)
    lam = np.sort(np.linalg.eigvalsh(cov))[::-1]
    dev = xy - xy.mean(axis=0)
    m2 = np.sum(dev * np.linalg.solve(cov, dev.T).T, axis=1)
    e = {f"{k}:n": int(d.sum()), f"{k}:missing": int(((runs["run_id"] != 0) & ~ok).sum()),
         f"{k}:lat0_deg": nominal[lat.name], f"{k}:lon0_deg": nominal[lon.name],
         f"{k}:nominal_time_s": nominal[f"impact_time_{body}_s"],
         f"{k}:nominal_speed_m_per_s": nominal[f"impact_speed_{body}_m_per_s"],
         f"{k}:mean_east_km": east.mean(), f"{k}:mean_north_km": north.mean(),
         f"{k}:cep_sample_km": np.median(np.hypot(*dev.T)), f"{k}:cep_gaussian_km": _cep_normal(cov)}
    for ns in (1, 2, 3):
        prob = math.erf(ns / math.sqrt(2))
        r = math.sqrt(-2 * math.log(1 - prob))
        e[f"{k}:ellipse:{ns}:probability"], e[f"{k}:ellipse:{ns}:coverage"] = prob, np.mean(m2 <= r * r)
        e[f"{k}:ellipse:{ns}:semi_major_km"], e[f"{k}:ellipse:{ns}:semi_minor_km"] = r * np.sqrt(lam)
        e[f"{k}:ellipse:{ns}:angle_deg"] = math.degrees(0.5 * math.atan2(2 * cov[0, 1], cov[0, 0] - cov[1, 1]))
    return e


def test_every_quoted_number_equals_the_one_computed_from_the_table(campaign):
    run_dir, _, parsed = campaign
    expected = _expected(run_dir)
    assert expected["runs_needed"] == 1644                  # docs/model.md §12.1
    assert set(parsed.numbers) == set(expected)
    for key, (value, text) in parsed.numbers.items():
        want = float(expected[key])
        if math.isnan(want):
            assert math.isnan(value) and text == "—", key
            continue
        assert value == pytest.approx(want, rel=1e-9, abs=1e-12), key
        shown = float(text[:-2]) / 100 if text.endswith(" %") else float(text)
        assert shown == pytest.approx(value, rel=1e-5, abs=5e-6), (key, text)


def test_report_embeds_every_figure_and_opens_offline(campaign):
    run_dir, html_path, parsed = campaign
    out = html_path.parent
    assert out == run_dir / "report"
    runs = pd.read_parquet(run_dir / "runs.parquet")
    hist = [f"hist_{c}" for c in build.histogram_columns(runs)]
    assert {"hist_periapsis_alt_km", "hist_apoapsis_alt_km", "hist_eccentricity", "hist_inclination_deg",
            "hist_isp_stage1_s", "hist_isp_stage2_s", "hist_isp_stage3_s", "hist_final_mass_kg",
            "hist_burnout_mass_stage1_kg", "hist_burnout_mass_stage3_kg"} <= set(hist)
    stems = hist + ["insertion_scatter", "fan_alt", "fan_speed", "fan_pitch_error", "fan_tvc_delta",
                    "tornado_periapsis", "footprint_stage1", "footprint_stage2", "footprint_fairing"]
    assert sorted(parsed.figures) == sorted(f"fig-{s}" for s in stems)
    for stem in stems:
        src = parsed.figures[f"fig-{stem}"]
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1]) == (out / f"{stem}.png").read_bytes()
    assert parsed.external == []                            # no external CSS, JS or images


def test_worst_runs_come_with_the_command_that_reruns_each_alone(campaign):
    run_dir, html_path, parsed = campaign
    text = html_path.read_text(encoding="utf-8")
    worst = [parsed.numbers[f"worst:{rank}:run_id"][0] for rank in range(1, 11)]
    assert worst[:2] == [200, 201]                          # errored runs: no periapsis at all
    for rid in worst:
        assert (f"bellerophon montecarlo --campaign campaigns/synthetic.toml --runs {rid} --seed 3 "
                f"--out {run_dir / 'rerun' / f'run{rid}'}") in text


def test_defaults_without_manifest_history_or_verdict_columns(tmp_path, capsys):
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=60, history_runs=0, manifest=False)
    runs = pd.read_csv(run_dir / "runs.csv").drop(columns=["success", "failure_mode"])
    runs.to_csv(run_dir / "runs.csv", index=False)
    (run_dir / "runs.parquet").unlink()
    (run_dir / "summary.json").unlink()
    results = reader.load_run_dir(run_dir)
    assert results.inputs == list(INPUTS)
    assert results.requirement_source == "default"
    assert results.periapsis_min_km == 300.0
    assert results.requirement.success_ratio == 0.9986
    assert results.runs.loc[results.runs.run_id == 5, "failure_mode"].item() == "impact"
    assert list(results.runs["success"]) == list((runs.status == "orbit") & (runs.periapsis_alt_km >= 300))
    assert main(["report", str(run_dir), "--out", str(tmp_path / "rep")]) == 0
    html_path = tmp_path / "rep" / "report.html"
    assert str(html_path) in capsys.readouterr().err
    parsed = _parse(html_path)
    assert "fig-fan_alt" not in parsed.figures
    assert "No <code>history.parquet</code>" in html_path.read_text(encoding="utf-8")
    assert "--seed" not in html_path.read_text(encoding="utf-8")


def test_short_requirement_form_is_read(tmp_path):
    make_campaign_dir(tmp_path, n=30, history_runs=0)
    manifest = json.loads((tmp_path / "manifest.json").read_text())
    manifest["campaign"]["requirement"] = {"periapsis_min_km": 320.0, "success_rate": 0.99}
    (tmp_path / "manifest.json").write_text(json.dumps(manifest))
    pd.read_parquet(tmp_path / "runs.parquet").drop(columns="failure_mode").to_parquet(tmp_path / "runs.parquet")
    results = reader.load_run_dir(tmp_path)
    assert (results.periapsis_min_km, results.requirement.success_ratio) == (320.0, 0.99)
    assert results.requirement_source == "manifest.json"
    runs = results.runs
    assert runs.loc[runs.run_id == 5, "failure_mode"].item() == "impact"
    assert (runs.failure_mode[runs.success] == "").all() and (runs.failure_mode[~runs.success] != "").all()


@pytest.mark.parametrize("damage", ["missing_dir", "no_table", "bad_parquet", "no_periapsis", "bad_manifest"])
def test_bad_run_dir_is_one_line_and_exit_2(tmp_path, capsys, damage):
    run_dir = tmp_path / "mc"
    if damage != "missing_dir":
        make_campaign_dir(run_dir, n=20, history_runs=0)
        if damage == "no_table":
            (run_dir / "runs.parquet").unlink()
            (run_dir / "runs.csv").unlink()
        elif damage == "bad_parquet":
            (run_dir / "runs.parquet").write_bytes(b"not parquet")
        elif damage == "no_periapsis":
            pd.read_parquet(run_dir / "runs.parquet").drop(columns="periapsis_alt_km").to_parquet(
                run_dir / "runs.parquet")
        else:
            (run_dir / "manifest.json").write_text("{not json")
    with pytest.raises(InputError):
        reader.load_run_dir(run_dir)
    assert main(["report", str(run_dir)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("bellerophon: error: ") and "Traceback" not in err


# --------------------------------------------------------------------------- analysis


def test_ellipse_convention_is_chi_square_2dof_at_the_1d_sigma_probabilities():
    for n, radius in [(1, 1.515), (2, 2.486), (3, 3.439)]:
        closed_form = math.sqrt(-2 * math.log(math.erfc(n / math.sqrt(2))))   # chi2(2) quantile
        assert dispersion.ellipse_scale(n) == pytest.approx(closed_form, rel=1e-12)
        assert dispersion.ellipse_scale(n) == pytest.approx(radius, abs=5e-4)
    rng = np.random.default_rng(1)
    xy = rng.multivariate_normal([300, 700], [[100, 60], [60, 400]], size=20000)
    for e in dispersion.covariance_ellipses(xy[:, 0], xy[:, 1]):
        assert e.coverage == pytest.approx(dispersion.sigma_probability(e.n_sigma), abs=0.01)
    e1 = dispersion.covariance_ellipses([0, 2, 0, 2], [0, 0, 1, 1], [1])[0]  # axis-aligned, var 4/3 and 1/3
    assert e1.center == (1.0, 0.5) and e1.angle_deg == pytest.approx(0.0, abs=1e-12)
    k1 = dispersion.ellipse_scale(1)
    assert e1.semi_axes == pytest.approx((k1 * math.sqrt(4 / 3), k1 * math.sqrt(1 / 3)))


def test_sensitivity_ranks_the_inputs_that_drive_the_output():
    rng = np.random.default_rng(2)
    df = pd.DataFrame(rng.standard_normal((500, 3)), columns=["a_s", "b_kg", "c_m"])
    df["const_m"], df["name"] = 1.0, "x"
    df["y_km"] = 3 * df.a_s - 1 * df.b_kg
    s = sensitivity.sensitivity(df, ["a_s", "b_kg", "c_m", "const_m", "name"], "y_km")
    assert list(s.table.index) == ["a_s", "b_kg", "c_m"]
    assert s.r2 == pytest.approx(1.0)
    assert s.table.src.to_numpy() == pytest.approx([3 / df.y_km.std() * df.a_s.std(),
                                                    -df.b_kg.std() / df.y_km.std(), 0], abs=1e-9)
    few = sensitivity.sensitivity(df.head(3), ["a_s", "b_kg", "c_m"], "y_km")
    assert np.isnan(few.r2) and few.table.src.isna().all()


def test_percentile_band_and_failure_modes():
    # run 2 is sampled at other times (its sampling restarted at an event): interpolated
    h = pd.DataFrame({"run_id": [1, 1, 1, 2, 2], "t_s": [0.0, 1.0, 2.0, 0.5, 1.5],
                      "v": [0.0, 10.0, 20.0, 2.0, 4.0]})                 # run 2: v = 2 t + 1
    band = bands.percentile_band(h, h["v"], (0, 50, 100))
    assert band.index.tolist() == [0.0, 1.0, 2.0]
    assert band.loc[0.0].tolist() == [0.0, 0.0, 0.0, 1] and band.loc[2.0].tolist() == [20.0, 20.0, 20.0, 1]
    assert band.loc[1.0].tolist() == [3.0, 6.5, 10.0, 2]
    runs = pd.DataFrame({"run_id": [1, 2, 3, 4], "reason": ["r", "s", "s", ""],
                         "failure_mode": ["impact", "impact", "impact", ""]})
    modes = failures.failure_modes(runs)
    assert modes.loc["impact"].tolist() == [3, 0.75, "s", [1, 2, 3]]
    assert failures.failure_modes(runs.tail(1)).empty


# --------------------------------------------------------------------------- awkward campaigns


def _rewrite_runs(run_dir, edit):
    runs = pd.read_parquet(run_dir / "runs.parquet")
    edit(runs)
    runs.to_parquet(run_dir / "runs.parquet", index=False)
    return runs


def test_outputs_that_do_not_vary_get_one_bar_and_the_report_builds(tmp_path):
    # a campaign that does not disperse the masses: burnout masses equal to rounding, which no
    # 40-bin histogram can be made of
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=60, history_runs=0)
    ramp = np.arange(60)

    def constant(runs):
        runs["final_mass_kg"] = 3.96 + 4.4e-16 * (ramp % 2)
        for k, m in ((1, 71.46), (2, 17.26), (3, 3.96)):
            runs[f"burnout_mass_stage{k}_kg"] = m + 1.4e-14 * (ramp % 3)
        runs["isp_stage3_s"] = 292.0
        runs["eccentricity"] = 1e-11 * (1 + 1e-15 * ramp)
    _rewrite_runs(run_dir, constant)
    html_path = build.build_report(run_dir)
    parsed = _parse(html_path)
    text = html_path.read_text(encoding="utf-8")
    for col in ("final_mass_kg", "burnout_mass_stage1_kg", "isp_stage3_s", "eccentricity"):
        assert f"fig-hist_{col}" in parsed.figures
        assert parsed.numbers[f"stat:{col}:std"][0] == pytest.approx(0.0, abs=1e-12)
    assert text.count("is constant over these runs (to rounding): one bar.") == 2 * 6   # alt text and caption
    assert "Histogram of periapsis alt [km]" in text


def test_every_dispersed_run_errored_with_history_says_there_is_nothing_to_show(tmp_path, capsys):
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=30, history_runs=1)       # history of run 0 only: every other run errored

    def errored(runs):
        d = runs["run_id"] != 0
        outputs = [c for c in runs.columns if c not in INPUTS and c not in reader.RUN_COLUMNS]
        runs.loc[d, outputs] = np.nan
        runs.loc[d, "status"], runs.loc[d, "reason"] = "error", "ValueError: synthetic"
        runs.loc[d, "success"], runs.loc[d, "failure_mode"] = False, "error"
    _rewrite_runs(run_dir, errored)
    assert main(["report", str(run_dir)]) == 0
    html_path = run_dir / "report" / "report.html"
    text = html_path.read_text(encoding="utf-8")
    assert "Trajectory fans</h2><p>Nothing to show" in text
    assert not [f for f in _parse(html_path).figures if f.startswith("fig-fan_")]
    assert "Fewer than two dispersed runs reached orbit" in text


@pytest.mark.parametrize("key, value, named", [
    ("seed", "abc", "seed"),
    ("seed", True, "seed"),
    ("requirement", 5, "requirement"),
    ("campaign.requirement", 5, "campaign.requirement"),
    ("campaign", "synthetic", "campaign"),
    ("campaign.name", 7, "campaign.name"),
    ("campaign.seed", 1.5, "campaign.seed"),
    ("campaign_file", ["a.toml"], "campaign_file"),
    ("inputs", "stage1.isp_vac_s", "inputs"),
    ("inputs", [1, 2], "inputs[0]"),
])
def test_a_wrong_typed_manifest_field_is_one_line_naming_it(tmp_path, capsys, key, value, named):
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=20, history_runs=0)
    manifest = json.loads((run_dir / "manifest.json").read_text())
    outer, _, inner = key.partition(".")
    if inner:
        manifest[outer][inner] = value
    else:
        manifest[outer] = value
    (run_dir / "manifest.json").write_text(json.dumps(manifest))
    assert main(["report", str(run_dir)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"bellerophon: error: {run_dir / 'manifest.json'}: {named}: expected ") and err.count("\n") == 1, err
    assert not (run_dir / "report").exists()


def test_report_html_is_written_atomically_and_a_failed_write_is_one_line(tmp_path, capsys, monkeypatch):
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=20, history_runs=0)
    out = tmp_path / "rep"
    out.mkdir()
    (out / "report.html").write_text("the previous report\n")
    fsync = os.fsync

    def disk_full_for_the_report(fd):
        if "report.html" in os.readlink(f"/proc/self/fd/{fd}"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return fsync(fd)
    monkeypatch.setattr(os, "fsync", disk_full_for_the_report)
    assert main(["report", str(run_dir), "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err == f"bellerophon: error: {out / 'report.html'}: No space left on device\n"
    assert (out / "report.html").read_text() == "the previous report\n"      # not half a new one
    assert not [p for p in os.listdir(out) if p.startswith(".tmp-")]
    monkeypatch.setattr(os, "fsync", fsync)
    assert main(["report", str(run_dir), "--out", str(out)]) == 0
    assert (out / "report.html").read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_names_with_markup_stay_escaped(tmp_path):
    run_dir = tmp_path / "mc"
    make_campaign_dir(run_dir, n=30, history_runs=0)
    manifest = json.loads((run_dir / "manifest.json").read_text())
    manifest["campaign"]["name"] = "<script>alert(1)</script>"
    manifest["campaign_file"] = "campaigns/<script>x</script>.toml"
    (run_dir / "manifest.json").write_text(json.dumps(manifest))
    _rewrite_runs(run_dir, lambda runs: runs.__setitem__("reason", "<script>alert(2)</script>"))
    html_path = build.build_report(run_dir)
    text = html_path.read_text(encoding="utf-8")
    assert "<script" not in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "&lt;script&gt;alert(2)&lt;/script&gt;" in text
    assert _parse(html_path).external == []
