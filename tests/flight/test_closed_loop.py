"""Closed-loop insertion guidance on B1 (docs/model.md §10.2): the flight, its inputs, the
shipped open/closed-loop campaign pair and the report's comparison."""
import json
import re
import shutil

import numpy as np
import pytest

from bellerophon.report import build, reader
from bellerophon.errors import InputError
from bellerophon.flight.simulate import run_nominal
from bellerophon.montecarlo.campaign import load_campaign
from bellerophon.montecarlo.campaign import REPO_ROOT

from synthetic import make_campaign_dir

CLOSED = ['stage2.steering_mode="linear_tangent"', 'stage2.steering_aim_mode="coast_apoapsis"',
          'stage3.steering_mode="linear_tangent"', 'stage3.steering_aim_mode="insertion"']
TARGET_KM = 750.0           # trajectories/b1/vehicle.toml guidance.target_alt_km
STAGE2_ISP_MINUS_3_SIGMA = "stage2.isp_vac_s=285.65"     # 290 s x (1 - 3 x 0.5 %), campaigns/default.toml


def _orbit(sets=(), dof=6):
    return run_nominal(None, list(sets), history_dt=None, dof=dof)[1].summary


@pytest.fixture(scope="module")
def nominal_closed():
    return _orbit(CLOSED)


def test_closed_loop_inserts_at_the_target_altitude(nominal_closed):
    """Nominal B1: stage 3 burns out horizontal at the target, which becomes the periapsis."""
    s = nominal_closed
    assert s["status"] == "orbit"
    assert abs(s["periapsis_alt_km"] - TARGET_KM) < 0.5
    assert s["apoapsis_alt_km"] > s["periapsis_alt_km"]


def test_closed_loop_beats_the_table_for_a_minus_3_sigma_stage2_isp():
    """−3σ stage-2 Isp: the open-loop table loses 113 km of periapsis; closed loop lowers the
    coast's apoapsis to what stage 3 can circularise and ends much closer to the target."""
    open_loop = _orbit([STAGE2_ISP_MINUS_3_SIGMA])
    closed = _orbit([STAGE2_ISP_MINUS_3_SIGMA, *CLOSED])
    miss = {name: max(abs(s["periapsis_alt_km"] - TARGET_KM), abs(s["apoapsis_alt_km"] - TARGET_KM))
            for name, s in (("open", open_loop), ("closed", closed))}
    assert closed["periapsis_alt_km"] > open_loop["periapsis_alt_km"] + 50.0
    assert miss["closed"] < 0.5 * miss["open"]
    assert closed["eccentricity"] < 0.25 * open_loop["eccentricity"]


def test_point_mass_mode_flies_the_same_guidance(nominal_closed):
    """--dof 3 with the closed loop: the same aim, and the same energy gap to the 6DOF as the
    open-loop table has (tests/flight/test_point_mass.py explains it); the closed loop puts all of that
    gap into the apoapsis, as the periapsis is pinned at the target."""
    s = _orbit(CLOSED, dof=3)
    assert abs(s["periapsis_alt_km"] - TARGET_KM) < 0.5
    gap_closed = nominal_closed["sma_km"] - s["sma_km"]
    gap_open = _orbit()["sma_km"] - _orbit(dof=3)["sma_km"]
    assert gap_open > 0.0 and abs(gap_closed - gap_open) < 2.0


def test_no_solution_falls_back_to_the_table():
    """Stage 2 aiming far below any reachable apoapsis has no solution at any tick: it flies the
    table, so the flight is the open-loop flight to the last digit."""
    table = _orbit()
    fallback = _orbit(["guidance.target_alt_km=50.0", *CLOSED[:2]])
    assert fallback["periapsis_alt_km"] == table["periapsis_alt_km"]
    assert fallback["apoapsis_alt_km"] == table["apoapsis_alt_km"]


@pytest.mark.parametrize("sets, key", [
    (['stage3.steering_mode="linear_tangent"'], "stage3.steering_aim_mode"),
    (['stage3.steering_mode="peg"'], "stage3.steering_mode"),
    (['stage3.steering_mode="linear_tangent"', 'stage3.steering_aim_mode="coast_apoapsis"'],
     "stage3.steering_aim_mode"),
    (['stage1.steering_mode="linear_tangent"', 'stage1.steering_aim_mode="coast_apoapsis"'],
     "stage1.steering_aim_mode"),
    (["guidance.target_alt_km=-5"], "guidance.target_alt_km"),
    (["guidance.solution_rate_Hz=0"], "guidance.solution_rate_Hz"),
])
def test_bad_guidance_input_names_the_key(sets, key):
    with pytest.raises(InputError) as err:
        run_nominal(None, sets, history_dt=None)
    assert key in str(err.value)


def test_closed_loop_needs_the_targets(tmp_path):
    """A vehicle without guidance.target_alt_km flying closed loop: the missing key is named."""
    src = REPO_ROOT / "trajectories" / "b1"
    shutil.copytree(src, tmp_path / "v")
    toml = tmp_path / "v" / "vehicle.toml"
    text = re.sub(r"^target_alt_km = .*$", "", toml.read_text(), flags=re.M)
    toml.write_text(text.replace("[stage3]\n", '[stage3]\nsteering_mode = "linear_tangent"\n'
                                               'steering_aim_mode = "insertion"\n'))
    with pytest.raises(InputError) as err:
        run_nominal(tmp_path / "v", (), history_dt=None)
    assert "guidance.target_alt_km" in str(err.value) and "vehicle.toml" in str(err.value)


def test_the_shipped_pair_differs_only_in_the_guidance():
    """campaigns/closed_loop.toml extends default.toml: same seed, runs, requirement and
    dispersions; only the [set] keys differ, and the base file enters the input hashes."""
    base = load_campaign(REPO_ROOT / "campaigns" / "default.toml")
    closed = load_campaign(REPO_ROOT / "campaigns" / "closed_loop.toml")
    assert (closed.seed, closed.runs, closed.requirement) == (base.seed, base.runs, base.requirement)
    assert [d.path for d in closed.dispersions] == [d.path for d in base.dispersions]
    assert closed.vehicle.get("stage2.steering_mode") == "linear_tangent"
    assert "steering_mode" not in base.vehicle.data["stage2"]
    assert REPO_ROOT / "campaigns" / "default.toml" in closed.files()


def test_campaign_set_and_extends_errors(tmp_path):
    camp = tmp_path / "c.toml"
    (tmp_path / "base.toml").write_text((REPO_ROOT / "campaigns" / "default.toml").read_text()
                                        .replace('"../trajectories/b1"', json.dumps(str(REPO_ROOT / "trajectories/b1"))))
    camp.write_text('[campaign]\nextends_file = "base.toml"\n[set]\nstage2.no_such_key_s = 1.0\n')
    with pytest.raises(InputError) as err:
        load_campaign(camp)
    assert "c.toml" in str(err.value) and "stage2.no_such_key_s" in str(err.value)
    camp.write_text('[campaign]\nextends_file = "missing.toml"\n')
    with pytest.raises(InputError) as err:
        load_campaign(camp)
    assert "missing.toml" in str(err.value)
    camp.write_text('[campaign]\nextends_file = "c.toml"\n')
    with pytest.raises(InputError) as err:
        load_campaign(camp)
    assert "campaign.extends_file" in str(err.value)
    (tmp_path / "d.toml").write_text('[campaign]\nextends_file = "c.toml"\n')
    camp.write_text('[campaign]\nextends_file = "base.toml"\n')
    with pytest.raises(InputError) as err:
        load_campaign(tmp_path / "d.toml")
    assert "extends no other" in str(err.value)
    camp.write_text('[campaign]\nextends_file = "base.toml"\nruns = 7\n[set]\nstage3.isp_vac_s = 291.0\n')
    c = load_campaign(camp)
    assert c.runs == 7 and c.vehicle.get("stage3.isp_vac_s") == 291.0
    assert c.dispersions and c.requirement.minimum == {"periapsis_alt_km": 300.0}


def test_report_compares_two_campaigns(tmp_path):
    """``report A --compare B``: both campaigns' success, interval, runs needed and σ, each the
    number computed from its own table, and whether the two drew the same inputs."""
    a, b = tmp_path / "a", tmp_path / "b"
    make_campaign_dir(a, n=200, seed=3, history_runs=0)
    make_campaign_dir(b, n=200, seed=4, history_runs=0)
    page = build.build_report(a, tmp_path / "rep", compare=b).read_text()
    q = {k: json.loads(v) for k, v in re.findall(r'data-q="(compare:[^"]+)" data-value="([^"]*)"', page)}
    for i, d in enumerate((a, b)):
        r = reader.load_run_dir(d)
        dispersed = r.runs[r.runs["run_id"] > 0]
        assert q[f"compare:{i}:n_runs"] == len(dispersed)
        assert q[f"compare:{i}:n_success"] == int(dispersed["success"].sum())
        orbit = dispersed[dispersed["status"] == "orbit"]["periapsis_alt_km"]
        assert q[f"compare:{i}:periapsis_alt_km:std"] == pytest.approx(np.std(orbit[np.isfinite(orbit)], ddof=1),
                                                                        rel=1e-12)
    assert q["compare:paired"] is False          # different seeds
    page = build.build_report(a, tmp_path / "rep2", compare=a).read_text()
    assert 'data-q="compare:paired" data-value="true"' in page
    assert (tmp_path / "rep" / "compare_periapsis_alt_km.png").stat().st_size > 1000
