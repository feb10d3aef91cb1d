"""End to end: `bellerophon nominal` flies the shipped B1 vehicle to a stable orbit."""
import json

import numpy as np
import pandas as pd
import pytest

from bellerophon.cli import main
from bellerophon.flight.output import HISTORY_COLUMNS, summary_columns


@pytest.fixture(scope="module")
def nominal_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("nominal")
    assert main(["nominal", "--out", str(out)]) == 0
    return out


def test_nominal_reaches_the_purdue_success_orbit(nominal_dir):
    s = json.loads((nominal_dir / "summary.json").read_text())
    assert [c.name for c in summary_columns(3)] == [k for k in s if k in {c.name for c in summary_columns(3)}]
    assert s["status"] == "orbit"
    assert s["periapsis_alt_km"] >= 300.0                     # Purdue success criterion
    assert s["apoapsis_alt_km"] >= s["periapsis_alt_km"]
    assert s["periapsis_alt_seed_km"] == pytest.approx(s["periapsis_alt_km"] + 6378.137 - 6356.75, abs=1e-9)
    assert 0.0 <= s["eccentricity"] < 0.05
    # a due-east launch from 28.5 deg N in an inertially fixed plane: inclination ~ latitude
    assert 28.3 < s["inclination_deg"] < 28.7
    # delivered Isp: vacuum Isp less the ambient-pressure loss (stage 1 starts at 30 km)
    assert 275.0 < s["isp_stage1_s"] < 280.0
    assert s["isp_stage2_s"] == pytest.approx(290.0, rel=1e-4)
    assert s["isp_stage3_s"] == pytest.approx(292.0, rel=1e-9)
    # burnout masses are the empty configurations of docs/model.md §11.2
    for k, m in ((1, 71.46), (2, 17.26), (3, 3.96)):
        assert s[f"burnout_mass_stage{k}_kg"] == pytest.approx(m, abs=1e-9)
    assert s["final_mass_kg"] == pytest.approx(3.96, abs=1e-9)
    assert s["burnout_time_stage1_s"] == pytest.approx(141.0 / (6300.0 / (280.0 * 9.80665)), abs=1e-9)
    assert 500 < s["max_qbar_Pa"] < 2000 and s["max_tvc_delta_deg"] < 10.0


def test_history_has_the_schema_columns_at_10_hz(nominal_dir):
    h = pd.read_parquet(nominal_dir / "history.parquet")
    c = pd.read_csv(nominal_dir / "history.csv")
    assert list(h.columns) == [col.name for col in HISTORY_COLUMNS] == list(c.columns)
    dt = np.diff(h["t_s"].to_numpy())
    assert np.median(dt) == pytest.approx(0.1, abs=1e-9)
    assert h["t_s"].iloc[0] == 0.0 and h["alt_m"].iloc[0] == pytest.approx(30000.0, abs=1e-6)
    assert h["lat_deg"].iloc[0] == pytest.approx(28.5, abs=1e-9)
    assert h["lon_deg"].iloc[0] == pytest.approx(-80.6, abs=1e-9)
    # quaternions stay unit; the vehicle starts vertical, heading east
    q = h[["q0", "q1", "q2", "q3"]].to_numpy()
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert h["pitch_deg"].iloc[0] == pytest.approx(90.0, abs=1e-6)
    # radius from ECI and ECEF columns agree (a frame rotation preserves length)
    r_eci = np.linalg.norm(h[["r_eci_x_m", "r_eci_y_m", "r_eci_z_m"]].to_numpy(), axis=1)
    r_ecef = np.linalg.norm(h[["r_ecef_x_m", "r_ecef_y_m", "r_ecef_z_m"]].to_numpy(), axis=1)
    assert np.allclose(r_eci, r_ecef, rtol=1e-14)
    assert set(h["stage"]) == {1, 2, 3}


def test_plots_are_written(nominal_dir):
    for name in ("altitude_speed", "pitch", "tvc", "qbar_mach", "ground_track"):
        png = nominal_dir / f"{name}.png"
        assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
