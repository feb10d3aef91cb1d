"""The ``margins`` and ``modes`` commands (bellerophon/commands/margins.py, modes.py), and the TVC-loop
margins in a Monte Carlo campaign (``montecarlo --margins``): its margin columns, and a campaign
requirement that bounds them, by name or by the vehicle's own ``[margins]`` limits."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bellerophon.cli import main
from bellerophon.commands import modes
from bellerophon.errors import InputError
from bellerophon.linear.slices import flight_with_margins, margin_table
from bellerophon.montecarlo.campaign import load_campaign
from bellerophon.results.requirement import parse_requirement
from bellerophon.vehicle import load_vehicle

ROOT = Path(__file__).resolve().parents[2]
SMALL = ROOT / "tests" / "data" / "small.toml"


def test_margins_command_writes_and_refuses_an_aircraft(tmp_path, capsys):
    assert main(["margins", "--every-s", "40", "--out", str(tmp_path / "m")]) == 0
    out = capsys.readouterr().out
    assert "min phase margin" in out and (tmp_path / "m" / "margins.csv").exists()
    assert any(p.name.startswith("nichols_") for p in (tmp_path / "m").iterdir())
    rcam = ROOT / "trajectories" / "rcam"
    assert main(["margins", str(rcam), "--out", str(tmp_path / "a")]) == 2
    assert main(["margins", "--every-s", "0", "--out", str(tmp_path / "b")]) == 2


def test_modes_help_says_it_handles_launchers_with_at_s(capsys):
    """Issue 16 §4: ``modes --help`` says it handles launchers too, and its usage shows that a
    launcher needs ``--at-s``."""
    with pytest.raises(SystemExit):
        main(["modes", "--help"])
    text = capsys.readouterr().out
    usage = text[:text.index("\n\n")]
    assert "LAUNCHER_DIR" in usage and "--at-s T" in usage and "AIRCRAFT_DIR" in usage
    assert "launcher" in modes.HELP and "--at-s" in modes.HELP


def test_montecarlo_margins_columns(tmp_path):
    """montecarlo --margins adds the margin columns to every run (absent without the option)."""
    assert main(["montecarlo", "-n", "3", "--jobs", "1", "--margins", "--out", str(tmp_path / "a")]) == 0
    runs = pd.read_parquet(tmp_path / "a" / "runs.parquet")
    assert np.isfinite(runs["min_phase_margin_deg"]).all() and (runs["min_phase_margin_deg"] > 0).all()
    nominal = runs[runs["run_id"] == 0].iloc[0]
    table, _ = margin_table(load_vehicle(), 10.0)
    assert nominal["min_phase_margin_deg"] == pytest.approx(table["phase_margin_deg"].min(), rel=1e-12)
    assert main(["montecarlo", "-n", "2", "--jobs", "1", "--out", str(tmp_path / "b")]) == 0
    assert "min_phase_margin_deg" not in pd.read_parquet(tmp_path / "b" / "runs.parquet").columns


def _margin_campaign(tmp_path, requirement):
    path = tmp_path / "margins.toml"
    path.write_text(f'[campaign]\nextends_file = "{SMALL}"\nname = "small-margins"\n\n{requirement}')
    return path


MIN_PHASE_30 = "[requirement]\n[requirement.min]\nperiapsis_alt_km = 300.0\nmin_phase_margin_deg = 30.0\n"


def test_a_margin_requirement_needs_margins(tmp_path, capsys):
    """Without --margins the runs have no margin columns: a requirement that bounds one is refused
    before anything runs, in one line naming the file, the key and --margins."""
    path = _margin_campaign(tmp_path, MIN_PHASE_30)
    assert main(["montecarlo", "--campaign", str(path), "-n", "4", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and "requirement.min.min_phase_margin_deg" in err and "--margins" in err
    assert not (tmp_path / "out" / "runs.parquet").exists()
    path = _margin_campaign(tmp_path, "[requirement]\nvehicle_margins = true\n")
    with pytest.raises(InputError, match="requirement.vehicle_margins.*--margins"):
        load_campaign(path)


def test_the_vehicle_margin_limits_become_bounds(tmp_path):
    """``vehicle_margins = true`` bounds the margin columns by the vehicle's [margins] limits (B1:
    6 dB both ways, 30 deg); a bound the campaign gives itself wins."""
    path = _margin_campaign(tmp_path, "[requirement]\nvehicle_margins = true\n[requirement.min]\n"
                                      "min_gain_margin_dB = 10.0\n")
    req = load_campaign(path, extra_columns=flight_with_margins.extra_columns).requirement
    assert req.minimum == {"min_phase_margin_deg": 30.0, "min_gain_margin_dB": 10.0}
    assert req.maximum == {"max_gain_margin_low_dB": -6.0}
    assert parse_requirement("manifest.json", req.written(), 3, written=True) == req    # read back by the report
    runs = pd.DataFrame({"status": ["orbit"] * 4, "min_phase_margin_deg": [46.6, 29.0, 46.6, 46.6],
                         "min_gain_margin_dB": [18.2, 18.2, 9.0, 18.2],
                         "max_gain_margin_low_dB": [-11.4, -11.4, -11.4, -float("inf")]})
    ok, mode = req.evaluate(runs)
    assert ok.tolist() == [True, False, False, True]
    assert mode.tolist() == ["", "min_phase_margin_deg<30", "min_gain_margin_dB<10", ""]


@pytest.mark.slow
def test_a_margin_requirement_judges_the_runs(tmp_path, capsys):
    """End to end: with --margins, the campaign's bound on the smallest phase margin is part of its
    requirement; a run short of it fails with that failure mode, and the success count (over the
    dispersed runs) falls by it. Small campaign, runs 0-3: run 3 flies a 10.9 deg phase margin."""
    path = _margin_campaign(tmp_path, MIN_PHASE_30)
    out = tmp_path / "out"
    assert main(["montecarlo", "--campaign", str(path), "-n", "4", "--jobs", "2", "--margins", "--out", str(out)]) == 0
    runs = pd.read_parquet(out / "runs.parquet").set_index("run_id")
    short = runs["min_phase_margin_deg"] < 30.0
    assert short.any() and not short.all()
    expected = (runs["status"] == "orbit") & (runs["periapsis_alt_km"] >= 300.0) & ~short
    assert (runs["success"] == expected).all()
    assert set(runs.loc[short & (runs["status"] == "orbit"), "failure_mode"]) == {"min_phase_margin_deg<30"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["requirement"]["min"]["min_phase_margin_deg"] == 30.0
    dispersed = runs.drop(index=0)
    assert summary["success"]["successes"] == int(dispersed["success"].sum()) < len(dispersed)
