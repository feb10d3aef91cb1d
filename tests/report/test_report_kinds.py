"""Each vehicle kind's report says what its runs are (an aircraft campaign's runs complete their
flight: no orbit, no impact footprint), and a ``montecarlo --margins`` campaign's report shows the
TVC-loop margins against the vehicle's ``[margins]`` limits."""
import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bellerophon.report.build import build_report
from synthetic import make_campaign_dir

REPO = Path(__file__).resolve().parents[2]


def _quoted(page):
    return {k: json.loads(v) for k, v in re.findall(r'data-q="([^"]+)" data-value="([^"]*)"', page)}


@pytest.fixture(scope="module")
def aircraft_page(tmp_path_factory):
    """campaigns/b747_pulse.toml, four runs, and its report."""
    from bellerophon.montecarlo.campaign import load_campaign
    from bellerophon.montecarlo.runner import RunOptions, run_campaign

    root = tmp_path_factory.mktemp("b747")
    campaign = load_campaign(REPO / "campaigns" / "b747_pulse.toml").replace(runs=4)
    run_campaign(campaign, RunOptions(out_dir=root / "mc", jobs_count=1, progress=False))
    return build_report(root / "mc", root / "rep").read_text()


def test_an_aircraft_report_speaks_of_completed_flights(aircraft_page):
    page = aircraft_page
    assert "<h2>Flight results</h2>" in page and "completed dispersed runs (status completed" in page
    for launcher_words in ("Orbit results", "in orbit", "reached orbit", "Impact footprint", "fairing",
                           "spent stage", "Insertion dispersion", "Trajectory fans"):
        assert launcher_words not in page, launcher_words
    assert "<h2>Sensitivity</h2>" in page


def test_a_margins_campaign_report_shows_the_margins_against_the_vehicle_limits(tmp_path):
    runs = make_campaign_dir(tmp_path / "mc", n=200, history_runs=0)
    rng = np.random.default_rng(5)
    n = len(runs)
    runs["min_phase_margin_deg"] = rng.normal(40.0, 5.0, n)            # some below B1's 30 deg
    runs["min_gain_margin_dB"] = rng.normal(9.0, 1.5, n)               # some below 6 dB
    runs["max_gain_margin_low_dB"] = rng.normal(-9.0, 1.5, n)          # some above -6 dB
    runs["min_delay_margin_s"] = rng.uniform(0.05, 0.2, n)             # no limit
    runs.to_parquet(tmp_path / "mc" / "runs.parquet", index=False)
    manifest_file = tmp_path / "mc" / "manifest.json"
    manifest = json.loads(manifest_file.read_text())
    manifest["vehicle"] = {"file": str(REPO / "trajectories" / "b1" / "vehicle.toml")}
    manifest_file.write_text(json.dumps(manifest))
    page = build_report(tmp_path / "mc", tmp_path / "rep").read_text()
    q = _quoted(page)
    assert "<h2>TVC-loop margins</h2>" in page
    ended = pd.read_parquet(tmp_path / "mc" / "runs.parquet")
    ended = ended[(ended["run_id"] != 0) & (ended["status"] == "orbit")]
    for col, limit, below in (("min_phase_margin_deg", 30.0, True), ("min_gain_margin_dB", 6.0, True),
                              ("max_gain_margin_low_dB", -6.0, False)):
        assert q[f"margin:{col}:limit"] == limit
        beyond = (ended[col] < limit) if below else (ended[col] > limit)
        assert q[f"margin:{col}:beyond"] == int(beyond.sum()) > 0
        assert q[f"margin:{col}:min"] == pytest.approx(ended[col].min(), rel=1e-12)
        assert f'id="fig-hist_{col}"' in page
    assert "margin:min_delay_margin_s:limit" not in q
    assert "stat:min_phase_margin_deg:n" not in q          # in the margins section, not the orbit results
