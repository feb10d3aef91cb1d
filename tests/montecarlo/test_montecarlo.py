"""Monte Carlo runner: determinism across jobs/backends/subsets/resume, failures as rows,
time limits, bad campaigns at the command line, and the CLI end to end.

Campaigns are small (<= 16 runs of the real B1 flight) to keep the suite short.
"""
import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from pandas.testing import assert_frame_equal

from bellerophon import cli
from bellerophon.flight.output import HISTORY_COLUMNS, summary_columns
from bellerophon.montecarlo import load_campaign, parse_runs, resolve_campaign, run_campaign
from bellerophon.montecarlo.sampling import draw_inputs
from bellerophon.progress import Progress, format_duration

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "tests" / "data"
SMALL = DATA / "small.toml"          # 16 runs, chunks of 2


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return env


# --- the table ---------------------------------------------------------------------------------

def test_table_columns_and_files(reference):
    df, out = reference
    campaign = load_campaign(SMALL)
    summary = [c.name for c in summary_columns(3) if c.name not in ("status", "reason")]
    assert list(df.columns) == ["run_id", "status", "reason", "success", "failure_mode",
                                *campaign.columns, *summary]
    assert df["run_id"].tolist() == list(range(16))
    assert df["success"].dtype == bool
    for name in ("runs.parquet", "runs.csv", "summary.json", "manifest.json", "inputs.parquet"):
        assert (out / name).exists(), name
    assert not (out / "history.parquet").exists()
    assert_frame_equal(pd.read_parquet(out / "runs.parquet"), df)
    csv = pd.read_csv(out / "runs.csv", keep_default_na=False, na_values=[""])
    np.testing.assert_array_equal(csv[summary].to_numpy(), df[summary].to_numpy())   # exact round trip
    # the inputs flown are the ones drawn in the parent, written first
    inputs = pd.read_parquet(out / "inputs.parquet").set_index("run_id")
    np.testing.assert_array_equal(inputs.to_numpy(), draw_inputs(campaign).to_numpy())
    np.testing.assert_array_equal(df[campaign.columns].to_numpy(), inputs.to_numpy())
    # run 0 is the nominal
    assert (df.loc[0, campaign.columns] == [d.nominal for d in campaign.dispersions]).all()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["state"] == "complete" and manifest["seed"] == 7 and manifest["n"] == 16
    assert manifest["campaign"]["sha256"] == campaign.sha256
    assert {"numpy", "numba", "bellerophon"} <= set(manifest["versions"])
    cols = {c["name"]: c for c in manifest["columns"]["runs"]}
    assert list(cols) == list(df.columns)
    assert cols["stage1.isp_vac_s"]["unit"] == "s" and cols["periapsis_alt_km"]["unit"] == "km"
    assert cols["launch.attitude_error_pitch_deg"]["unit"] == "deg"


def test_jobs_two_equals_jobs_one(reference, tmp_path):
    df = run_campaign(SMALL, jobs_count=2, out_dir=tmp_path, progress=False, chunk_runs_count=3)
    assert_frame_equal(df, reference[0])
    assert (tmp_path / "runs.csv").read_text() == (reference[1] / "runs.csv").read_text()


def test_dask_local_cluster_equals_local(reference, tmp_path):
    distributed = pytest.importorskip("distributed")
    import logging
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        df = run_campaign(SMALL, backend="dask", scheduler=cluster.scheduler_address, out_dir=tmp_path,
                          progress=False, chunk_runs_count=5)
    assert_frame_equal(df, reference[0])


def test_runs_subset_reproduces_rows(reference, tmp_path):
    df = run_campaign(SMALL, run_ids=[11, 0, 5], jobs_count=1, out_dir=tmp_path, progress=False)
    assert_frame_equal(df, reference[0].iloc[[0, 5, 11]].reset_index(drop=True))


def test_sigkill_mid_campaign_then_resume_equals_uninterrupted(reference, tmp_path):
    out = tmp_path / "mc"
    chunks = out / "chunks"
    proc = subprocess.Popen([sys.executable, "-m", "bellerophon", "montecarlo", "--campaign", str(SMALL),
                             "--jobs", "1", "--out", str(out)], cwd=tmp_path, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if chunks.is_dir() and len(list(chunks.glob("runs-*.parquet"))) >= 2:
                break
            time.sleep(0.005)
        assert proc.poll() is None, proc.stderr.read().decode()
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
        proc.stderr.close()
    finished = sorted(chunks.glob("runs-*.parquet"))
    assert 2 <= len(finished) < 8, "the campaign was not interrupted mid-way"
    assert not (out / "runs.parquet").exists()
    for f in finished:                      # a finished chunk is never corrupt
        assert len(pd.read_parquet(f)) == 2
    df = run_campaign(SMALL, jobs_count=1, out_dir=out, resume=True, progress=False)
    assert_frame_equal(df, reference[0])
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["runs_flown_now"] == 16 - 2 * len(finished)
    # resuming a complete campaign flies nothing and gives the same table
    again = run_campaign(SMALL, jobs_count=1, out_dir=out, resume=True, progress=False)
    assert_frame_equal(again, reference[0])
    assert json.loads((out / "manifest.json").read_text())["runs_flown_now"] == 0


def test_resume_refuses_a_different_campaign(reference, tmp_path):
    from bellerophon.errors import InputError
    with pytest.raises(InputError, match="seed"):
        run_campaign(SMALL, seed=8, jobs_count=1, out_dir=reference[1], resume=True, progress=False, run_ids=[0])
    with pytest.raises(InputError, match="--resume"):
        run_campaign(SMALL, jobs_count=1, out_dir=tmp_path / "empty", resume=True, progress=False)


def test_history_long_format_is_subset_independent(tmp_path):
    a = run_campaign(SMALL, run_ids=[0, 3], jobs_count=1, out_dir=tmp_path / "a", history_dt_s=20.0, progress=False)
    b = run_campaign(SMALL, run_ids=[3], jobs_count=1, out_dir=tmp_path / "b", history_dt_s=20.0, progress=False)
    ha = pd.read_parquet(tmp_path / "a" / "history.parquet")
    hb = pd.read_parquet(tmp_path / "b" / "history.parquet")
    assert list(ha.columns) == ["run_id"] + [c.name for c in HISTORY_COLUMNS]
    assert ha["run_id"].is_monotonic_increasing and set(ha["run_id"]) == {0, 3}
    assert_frame_equal(ha[ha.run_id == 3].reset_index(drop=True), hb)
    t = ha.loc[ha.run_id == 0, "t_s"].to_numpy()
    assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(a.loc[0, "flight_time_s"])
    assert_frame_equal(a.iloc[[1]].reset_index(drop=True), b)
    manifest = json.loads((tmp_path / "a" / "manifest.json").read_text())
    assert [c["name"] for c in manifest["columns"]["history"]] == list(ha.columns)


# --- failures are rows ------------------------------------------------------------------------------

def test_impossible_dispersions_are_rows_and_the_campaign_goes_on(tmp_path):
    df = run_campaign(DATA / "impossible.toml", jobs_count=2, out_dir=tmp_path, progress=False)
    assert df["run_id"].tolist() == list(range(8))
    inert = df["stage3.inert_mass_kg"]
    bad = df[inert <= 0]
    assert len(bad) >= 1
    assert (bad["status"] == "error").all() and not bad["success"].any()
    assert bad["reason"].str.contains("stage3.inert_mass_kg").all()
    assert bad["periapsis_alt_km"].isna().all()
    assert (df.loc[inert > 0, "status"] != "error").all()       # the others flew
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["failures"]["error"] == len(bad)
    assert summary["success"]["runs"] == 7


CRAWL = {"simulation.gnc_rate_powered_Hz": 10000.0, "simulation.steps_per_tick_count": 100}
"""A real flight that crawls: 10^6 RK4 steps per second of powered flight (minutes per flight)."""


def flaky_flight(vehicle, history_dt=None, wall_budget_s=None):
    """The real flight, except that by stage-1 Isp it raises, crawls or goes non-finite."""
    from bellerophon.flight.simulate import run_flight
    isp = vehicle.get("stage1.isp_vac_s")
    if isp < 279.3:
        raise ZeroDivisionError("synthetic failure")
    if isp > 280.7:          # a crawling run: must be stopped by the wall-time budget
        return run_flight(vehicle.with_overrides(CRAWL), history_dt=history_dt, wall_budget_s=wall_budget_s)
    res = run_flight(vehicle, history_dt=history_dt, wall_budget_s=wall_budget_s)
    if isp < 279.6:
        res.summary.update(status="non_finite", reason="state went non-finite (synthetic)")
    return res


def test_exceptions_hangs_and_non_finite_flights_are_rows(tmp_path):
    df = run_campaign(SMALL, jobs_count=2, out_dir=tmp_path, progress=False, run_timeout_s=0.5, flight=flaky_flight)
    isp = df["stage1.isp_vac_s"]
    assert len(df) == 16
    assert (df.loc[isp < 279.3, "status"] == "error").all()
    assert df.loc[isp < 279.3, "reason"].str.contains("ZeroDivisionError: synthetic failure").all()
    assert (df.loc[isp > 280.7, "status"] == "timeout").all()
    assert (df.loc[(isp >= 279.3) & (isp < 279.6), "status"] == "non_finite").all()
    assert {"error", "timeout", "non_finite"} <= set(df["status"])
    assert not df.loc[df.status.isin(["error", "timeout", "non_finite"]), "success"].any()
    errors = (tmp_path / "errors.txt").read_text()
    assert "ZeroDivisionError" in errors and "Traceback" in errors


def test_real_flights_over_budget_time_out(tmp_path):
    df = run_campaign(SMALL, runs_count=3, jobs_count=1, out_dir=tmp_path, progress=False, run_timeout_s=1e-4)
    assert (df["status"] == "timeout").all()
    assert df["reason"].str.contains("wall-time limit").all()


# --- command line ----------------------------------------------------------------------------------

def _bad_campaigns():
    from test_campaign import BAD
    return sorted(k for k in BAD if k in ("unknown_path", "negative_sigma", "unknown_distribution",
                                           "malformed_toml", "unknown_mode", "missing_runs"))


@pytest.mark.parametrize("name", _bad_campaigns())
def test_bad_campaign_one_line_exit_2_no_run(tmp_path, capsys, name):
    from test_campaign import BAD, bad_campaign_text
    path = tmp_path / f"{name}.toml"
    path.write_text(bad_campaign_text(name))
    out = tmp_path / "out"
    rc = cli.main(["montecarlo", "--campaign", str(path), "--out", str(out)])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert rc == 2
    assert len(lines) == 1 and str(path) in lines[0] and BAD[name][1] in lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    assert not out.exists()                  # nothing ran, nothing was written


def test_bad_campaign_in_a_subprocess_has_no_traceback(tmp_path):
    path = tmp_path / "bad.toml"
    text = (DATA / "small.toml").read_text().replace("../../trajectories/b1", str(REPO / "trajectories" / "b1"))
    path.write_text(text.replace("stage1.isp_vac_s", "stage1.isp_vacc_s"))
    p = subprocess.run([sys.executable, "-m", "bellerophon", "montecarlo", "--campaign", str(path),
                        "--out", str(tmp_path / "out")], capture_output=True, text=True, env=_env(), timeout=120)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and "Traceback" not in p.stderr
    assert "stage1.isp_vacc_s" in p.stderr and str(path) in p.stderr
    assert not (tmp_path / "out").exists()


def test_cli_end_to_end(tmp_path):
    out = tmp_path / "mc"
    p = subprocess.run([sys.executable, "-m", "bellerophon", "montecarlo", "--campaign", str(SMALL), "-n", "6",
                        "--jobs", "2", "--out", str(out), "--history-dt", "50", "--strict", "--seed", "99"],
                       capture_output=True, text=True, env=_env(), timeout=300, cwd=tmp_path)
    assert "Traceback" not in p.stderr, p.stderr
    df = pd.read_parquet(out / "runs.parquet")
    assert p.returncode == (1 if (~df["success"]).any() else 0), p.stderr
    assert len(df) == 6
    for word in ("success:", "95 % CI", "runs needed", "periapsis_alt_km", "inclination_deg", "failures by mode"):
        assert word in p.stdout
    assert "runs 6/6" in p.stderr and "runs/s" in p.stderr           # the progress bar
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 99 and summary["runs_in_table"] == 6
    assert set(pd.read_parquet(out / "history.parquet")["run_id"]) <= set(range(6))
    # without --strict the exit status is 0 whatever the runs did
    assert cli.main(["montecarlo", "--campaign", str(SMALL), "-n", "2", "--jobs", "1", "--runs", "1",
                     "--out", str(tmp_path / "one")]) == 0


def test_parse_runs_and_default_campaign(tmp_path, monkeypatch):
    assert list(parse_runs("0,17,400-403")) == [0, 17, 400, 401, 402, 403]
    assert list(parse_runs("5, 3-4,4")) == [3, 4, 5] and len(parse_runs("0-9999999")) == 10_000_000
    from bellerophon.errors import InputError
    with pytest.raises(InputError, match="--runs"):
        parse_runs("3-1")
    with pytest.raises(InputError, match="--runs"):
        parse_runs("a")
    monkeypatch.chdir(tmp_path)
    assert resolve_campaign(None) == REPO / "campaigns" / "default.toml"
    (tmp_path / "campaigns").mkdir()
    (tmp_path / "campaigns" / "default.toml").write_text("")
    assert resolve_campaign(None) == Path("campaigns") / "default.toml"


def test_progress_bar_rate_and_eta():
    now = [0.0]
    stream = io.StringIO()
    bar = Progress(total=100, initial=20, stream=stream, clock=lambda: now[0], log_interval=0.0)
    with bar:
        now[0] = 10.0
        bar.update(40)          # 40 runs in 10 s -> 4 runs/s, 40 left -> 10 s
        assert bar.rate == pytest.approx(4.0) and bar.eta == pytest.approx(10.0)
        now[0] = 20.0
        bar.update(40)
    text = stream.getvalue()
    assert "60/100" in text and "4.0 runs/s" in text and "ETA 0:10" in text and "100/100" in text
    assert format_duration(3723) == "1:02:03" and format_duration(None) == "--:--"


# --- a worker process that dies -------------------------------------------------------------------

CRASH_ABOVE_KG = 3.07
STUCK_ABOVE_S = 283.1


def crashing_flight(vehicle, history_dt=None, wall_budget_s=None):
    """The real flight, except that a heavy stage 3 kills the process with a segfault and a
    high stage-1 Isp blocks in C code, where no Python-level timeout can reach it."""
    from bellerophon.flight.simulate import run_flight
    if vehicle.get("stage3.inert_mass_kg") > CRASH_ABOVE_KG:
        import ctypes
        ctypes.string_at(0)          # a real segmentation fault
    if vehicle.get("stage1.isp_vac_s") > STUCK_ABOVE_S:
        time.sleep(3600)
    return run_flight(vehicle, history_dt=history_dt, wall_budget_s=wall_budget_s)


def test_runs_that_kill_or_wedge_their_worker_are_rows(reference, tmp_path):
    inputs = draw_inputs(load_campaign(SMALL))
    heavy = inputs.index[inputs["stage3.inert_mass_kg"] > CRASH_ABOVE_KG].tolist()
    stuck = inputs.index[inputs["stage1.isp_vac_s"] > STUCK_ABOVE_S].tolist()
    assert len(heavy) == 1 and len(stuck) == 1
    ids = sorted([1, 4] + heavy + stuck)
    df = run_campaign(SMALL, run_ids=ids, jobs_count=2, out_dir=tmp_path, progress=False, flight=crashing_flight,
                      run_timeout_s=1.0, chunk_runs_count=1).set_index("run_id")
    assert df.loc[heavy[0], "status"] == "error"
    assert "crashed" in df.loc[heavy[0], "reason"] and "Segmentation fault" in df.loc[heavy[0], "reason"]
    assert df.loc[stuck[0], "status"] == "timeout" and "stuck outside Python" in df.loc[stuck[0], "reason"]
    ref = reference[0].set_index("run_id")
    assert_frame_equal(df.loc[[1, 4]], ref.loc[[1, 4]])
    assert not list((tmp_path / "chunks").glob(".inflight-*"))
