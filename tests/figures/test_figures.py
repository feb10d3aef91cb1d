"""bellerophon.figures: the figures show the numbers they claim, PNGs are written, no pyplot
state is created, and the physics never imports matplotlib."""
import ast
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bellerophon.analysis import bands, dispersion, sensitivity
from bellerophon.figures import campaign, common, flight
from synthetic import make_campaign_dir, synthetic_flight, synthetic_summary

PACKAGE = Path(common.__file__).resolve().parents[1]


def _png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def test_nominal_figures_write_one_png_each(tmp_path):
    paths = flight.nominal_figures(synthetic_flight(t_end_s=60.0), synthetic_summary(), tmp_path / "plots")
    assert [p.name for p in paths] == ["altitude_speed.png", "pitch.png", "tvc.png", "qbar_mach.png",
                                       "ground_track.png"]
    for p in paths:
        width, height = _png_size(p)
        assert width >= 800 and height >= 500


def test_figures_leave_no_pyplot_state():
    code = ("import sys\n"
            "from bellerophon.figures import flight\n"
            "sys.path.insert(0, 'tests'); from synthetic import synthetic_flight, synthetic_summary\n"
            "import tempfile; flight.nominal_figures(synthetic_flight(60.0, 1.0), synthetic_summary(), tempfile.mkdtemp())\n"
            "assert 'matplotlib.pyplot' not in sys.modules\n")
    subprocess.run([sys.executable, "-c", code], check=True, cwd=PACKAGE.parent)


def _imports(path):
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            names |= {f"{node.module}"} | {f"{node.module}.{a.name}" for a in node.names}
    return names


def test_physics_never_imports_matplotlib():
    physics = sorted(PACKAGE.joinpath("core").glob("*.py"))
    physics += sorted(PACKAGE.joinpath("flight").glob("*.py")) + sorted(PACKAGE.joinpath("params").glob("*.py"))
    assert physics
    for path in physics:
        bad = {n for n in _imports(path) if "matplotlib" in n or "figures" in n}
        assert not bad, f"{path.name} imports {bad}"


def test_labels_carry_the_unit():
    assert common.label("periapsis_alt_km") == "periapsis alt [km]"
    assert common.label("v_eci_x_m_per_s") == "v eci x [m/s]"
    assert common.label("stage1.isp_vac_s") == "stage1.isp vac [s]"
    assert common.label("eccentricity") == "eccentricity"


def test_ground_track_breaks_at_the_antimeridian():
    h = synthetic_flight(t_end_s=60.0, dt_s=1.0)
    h["lon_deg"] = (170.0 + h["t_s"] + 180.0) % 360.0 - 180.0         # 170 .. 180 | -180 .. -130
    line = flight.ground_track_figure(h).axes[0].lines[0]
    x = np.asarray(line.get_xdata(), float)
    assert np.isnan(x).sum() == 1 and np.nanmax(np.abs(np.diff(x))) < 2.0


def test_histogram_marks_mean_sigma_and_percentiles():
    rng = np.random.default_rng(4)
    x = np.append(rng.normal(330.0, 12.0, 500), [np.nan, np.inf])
    ax = campaign.histogram_figure(x, "periapsis_alt_km").axes[0]
    finite = x[np.isfinite(x)]
    mean, std = finite.mean(), finite.std(ddof=1)
    marks = sorted(line.get_xdata()[0] for line in ax.lines)
    assert marks == pytest.approx(sorted([mean, mean - std, mean + std, np.percentile(finite, 1),
                                          np.percentile(finite, 99)]))
    assert ax.get_xlabel() == "periapsis alt [km]"
    assert "500 runs (2 without a value)" in ax.get_title()
    assert len(ax.get_legend().get_texts()) == 4


def test_insertion_scatter_shows_orbit_runs_ellipses_and_requirement(tmp_path):
    runs = make_campaign_dir(tmp_path, n=120, history_runs=0)
    ax = campaign.insertion_scatter_figure(runs, 300.0).axes[0]
    orbit = (runs.status == "orbit") & (runs.run_id != 0)
    assert sum(len(c.get_offsets()) for c in ax.collections) == orbit.sum()
    ellipses = [p for p in ax.patches if "ellipse" in p.get_label()]
    assert len(ellipses) == 3
    expected = dispersion.covariance_ellipses(runs.periapsis_alt_km[orbit], runs.apoapsis_alt_km[orbit])
    for patch, e in zip(ellipses, expected):
        assert patch.width == pytest.approx(2 * e.semi_axes[0]) and patch.center == pytest.approx(e.center)
    assert any(line.get_xdata()[0] == 300.0 for line in ax.lines)   # the requirement line
    few = campaign.insertion_scatter_figure(runs.head(3), None).axes[0]
    assert not few.patches


def test_fan_shows_the_band_of_the_dispersed_runs_and_the_nominal(tmp_path):
    frames = [synthetic_flight(50.0 + k, 1.0, pitch_bias_deg=0.1 * k).assign(run_id=k) for k in range(6)]
    history = pd.concat(frames, ignore_index=True)
    ax = campaign.fan_figure(history, "pitch_error").axes[0]
    median = ax.lines[0]
    dispersed = history[history.run_id != 0]
    err = (dispersed.pitch_deg - dispersed.pitch_cmd_deg).groupby(dispersed.t_s).median()
    assert np.asarray(median.get_ydata()) == pytest.approx(err.to_numpy())
    assert ax.lines[1].get_label() == "run 0 (nominal)"
    written = campaign.fan_figures(history.drop(columns="tvc_delta_deg"), tmp_path)
    assert [p.name for p in written] == ["fan_alt.png", "fan_speed.png", "fan_pitch_error.png"]


def test_tornado_ranks_inputs_strongest_on_top():
    table = pd.DataFrame({"spearman": [0.8, -0.4, 0.1], "src": [0.79, -0.41, 0.05]},
                         index=["stage1.isp_vac_s", "stage1.propellant_mass_kg", "environment.density_scale"])
    ax = campaign.tornado_figure(sensitivity.Sensitivity("periapsis_alt_km", table, 0.97, 399)).axes[0]
    assert [t.get_text() for t in ax.get_yticklabels()][::-1] == list(table.index)
    assert "R² = 0.970" in ax.get_title()


@pytest.mark.parametrize("values", [
    np.full(50, 1e-11) * (1 + 1e-15 * np.arange(50)),          # equal to rounding: 40 bins cannot be made
    np.full(50, 3.96),
    np.zeros(50),
], ids=["rounding", "equal", "zero"])
def test_a_constant_output_is_one_bar(values):
    x = np.append(values, np.nan)
    ax = campaign.histogram_figure(x, "burnout_mass_stage3_kg").axes[0]
    assert len(ax.patches) == 1 and ax.patches[0].get_height() == 50
    lo, hi = ax.get_xlim()
    assert lo < values.mean() < hi
    assert ax.get_title().startswith("burnout mass stage3 [kg]: 50 runs, constant")
    assert ax.get_title().endswith("(1 without a value)")


def test_a_varying_output_is_not_constant():
    assert not common.is_constant([300.0, 300.0 + 1e-6])
    assert common.is_constant([300.0, 300.0 + 1e-12, np.nan])


def test_no_dispersed_history_gives_no_fans(tmp_path):
    nominal = synthetic_flight(50.0, 1.0).assign(run_id=0)
    assert campaign.fan_figures(nominal, tmp_path) == []
    with pytest.raises(ValueError, match="at least one dispersed run"):
        campaign.fan_figure(nominal, "alt")
    band = bands.percentile_band(nominal.iloc[:0], nominal["alt_m"].iloc[:0])
    assert band.empty and list(band.columns) == ["p1", "p50", "p99", "n"]


def test_save_writes_through_the_atomic_writer(tmp_path, monkeypatch):
    path = tmp_path / "fig.png"
    path.write_bytes(b"old")

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")
    fig = campaign.histogram_figure(np.arange(10.0), "periapsis_alt_km")
    monkeypatch.setattr(fig, "savefig", broken)
    with pytest.raises(OSError) as e:
        common.save(fig, path)
    assert e.value.filename == str(path) and path.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png"]
