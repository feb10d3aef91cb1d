"""Monte Carlo runner under stress: changed inputs on resume, two campaigns on one directory,
reruns that fail, huge run counts, absurd history steps and job counts, crawling flights on
every backend, a stuck nominal, Ctrl-C / SIGTERM, a full disk, unreachable schedulers.

Each test states the failure it guards against; the flights are the real B1 flight (a "crawling"
flight is the real one with 10^6 RK4 steps per second of powered flight). The tests assert what
happened, never how long it took: :data:`HANG_GUARD_S` only catches a hang, and
benchmarks/bench_stops.py prints the times.
"""
import errno
import json
import os
import re
import resource
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from pandas.testing import assert_frame_equal

from bellerophon import cli
from bellerophon.montecarlo import backends
from bellerophon.errors import InputError
from bellerophon.montecarlo import RunSet, load_campaign, parse_runs, run_campaign
from bellerophon.montecarlo.backends import usable_cores
from bellerophon.montecarlo.runner import RunOptions, resolve

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "tests" / "data" / "small.toml"          # 16 runs, chunks of 2
B1 = REPO / "trajectories" / "b1"
CRAWL_DISPERSIONS = '''
[[dispersion]]
path = "simulation.gnc_rate_powered_Hz"
dist = "choice"
mode = "set"
values = [10000.0]

[[dispersion]]
path = "simulation.steps_per_tick_count"
dist = "choice"
mode = "set"
values = [100.0]
'''
HANG_GUARD_S = 60.0
"""Fails a test only if something hangs, or waits for the end of a crawling flight's first burn
(minutes of compute); far above what a loaded machine adds to a slice or a signal (milliseconds)."""


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(REPO) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _small_text(vehicle=B1):
    return SMALL.read_text().replace('"../../trajectories/b1"', json.dumps(str(vehicle)))


def _crawl_campaign(tmp_path, runs=3, timeout_s=1.0, chunk=1, vehicle=B1):
    """Runs 1.. crawl (minutes each unstopped); run 0 is the ordinary nominal."""
    path = tmp_path / "crawl.toml"
    path.write_text(f'[campaign]\nvehicle = {json.dumps(str(vehicle))}\nruns = {runs}\nseed = 1\n'
                    f'chunk_runs_count = {chunk}\nrun_timeout_s = {timeout_s}\n' + CRAWL_DISPERSIONS)
    return path


def _spent(reason):
    return float(re.search(r"stopped after ([0-9.]+) s", reason).group(1))


def _err_lines(capsys):
    err = capsys.readouterr().err
    return [line for line in err.splitlines() if not line.startswith("runs ")], err


# --- resume: every input file is part of the campaign --------------------------------------------

@pytest.mark.parametrize("changed", ["steering.csv", "aero.csv", "vehicle.toml"])
def test_resume_refuses_when_any_vehicle_file_changed(tmp_path, changed):
    """Before: only vehicle.toml was hashed; a changed steering table resumed silently and the
    table mixed flights of two vehicles."""
    vehicle = tmp_path / "b1"
    shutil.copytree(B1, vehicle)
    campaign = tmp_path / "c.toml"
    campaign.write_text(_small_text(vehicle))
    out = tmp_path / "mc"
    run_campaign(campaign, jobs_count=1, out_dir=out, progress=False, run_ids=[0, 1])
    manifest = json.loads((out / "manifest.json").read_text())
    assert {Path(e["file"]).name for e in manifest["input_files"]} == {"c.toml", "vehicle.toml", "steering.csv",
                                                                       "aero.csv", "wind.csv"}
    with open(vehicle / changed, "a") as fh:
        fh.write("# edited after the campaign started\n")
    with pytest.raises(InputError, match=re.escape(str(vehicle / changed))) as info:
        run_campaign(campaign, jobs_count=1, out_dir=out, progress=False, run_ids=[0, 1, 2], resume=True)
    assert "changed since the campaign started" in str(info.value) and "\n" not in str(info.value)


# --- one campaign per directory; chunks carry their campaign --------------------------------------

def test_a_second_campaign_on_the_same_out_is_refused_naming_the_pid(tmp_path, capsys):
    """Before: the second run cleared the first one's files (FileNotFoundError in the first) and a
    later --resume assembled rows of both seeds."""
    out = tmp_path / "mc"
    proc = subprocess.Popen([sys.executable, "-m", "bellerophon", "montecarlo", "--campaign", str(SMALL),
                             "-n", "2000", "--jobs", "1", "--out", str(out)], cwd=tmp_path, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not list((out / "chunks").glob("runs-*.parquet")):
            time.sleep(0.02)
        assert proc.poll() is None
        rc = cli.main(["montecarlo", "--campaign", str(SMALL), "-n", "4", "--seed", "8", "--jobs", "1",
                       "--out", str(out)])
        lines, err = _err_lines(capsys)
        assert rc == 2 and len(lines) == 1, err
        assert str(out) in lines[0] and f"process {proc.pid}" in lines[0] and "Traceback" not in err
        assert proc.poll() is None                     # the first campaign goes on undisturbed
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.wait(30)
    assert proc.returncode == 143
    assert json.loads((out / "manifest.json").read_text())["seed"] == 7
    # the lock is released with the process: the directory can be used again at once
    run_campaign(SMALL, jobs_count=1, out_dir=out, progress=False, resume=True, runs_count=2000, run_ids=[0])


def test_a_chunk_of_another_campaign_is_ignored_and_flown_again(reference, tmp_path, capsys):
    """Before: any runs-*.parquet in chunks/ went into the table, whatever seed it was flown with."""
    other = tmp_path / "seed8"
    run_campaign(SMALL, seed=8, jobs_count=1, out_dir=other, progress=False, run_ids=[2, 3, 4, 5])
    out = tmp_path / "mc"
    shutil.copytree(reference[1], out)
    mine = sorted((out / "chunks").glob("runs-*.parquet"))
    for f in mine[1:3]:                                   # runs 2..5 of seed 7 are missing now
        f.unlink()
    foreign = sorted((other / "chunks").glob("runs-*.parquet"))
    for f in foreign:
        shutil.copy(f, out / "chunks" / f.name)
    legacy = out / "chunks" / "runs-0000006-0000007-00000000.parquet"   # a chunk without any stamp
    pd.read_parquet(foreign[0]).assign(run_id=[6, 7]).to_parquet(legacy, index=False)
    for f in mine:
        if f.name.startswith("runs-0000006"):
            f.unlink()
    capsys.readouterr()
    df = run_campaign(SMALL, jobs_count=1, out_dir=out, progress=False, resume=True)
    assert_frame_equal(df, reference[0])
    err = capsys.readouterr().err
    assert err.count("ignoring chunk") == len(foreign) + 1
    assert "seed 8" in err and "no campaign stamp" in err
    assert json.loads((out / "manifest.json").read_text())["runs_flown_now"] == 6


# --- a rerun never destroys earlier results before it is complete ------------------------------------

def interrupting_flight(vehicle, history_dt=None, wall_budget_s=None):
    """The real flight; a Ctrl-C while flying a low stage-1 Isp run."""
    from bellerophon.flight.simulate import run_flight
    if vehicle.get("stage1.isp_vac_s") < 279.0:
        raise KeyboardInterrupt
    return run_flight(vehicle, history_dt=history_dt, wall_budget_s=wall_budget_s)


def _snapshot(out):
    return {str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*") if p.is_file() and p.name != ".lock"}


def test_a_failed_rerun_leaves_the_earlier_results(reference, tmp_path):
    """Before: runs.parquet, summary.json and the chunks were deleted before the backend even
    connected; an unreachable scheduler, or an interruption, left nothing."""
    out = tmp_path / "mc"
    shutil.copytree(reference[1], out)
    before = _snapshot(out)
    with pytest.raises(InputError, match="--scheduler"):
        run_campaign(SMALL, seed=9, out_dir=out, progress=False, backend="dask", scheduler="tcp://127.0.0.1:1")
    assert _snapshot(out) == before
    with pytest.raises(KeyboardInterrupt):
        run_campaign(SMALL, seed=9, jobs_count=1, out_dir=out, progress=False, flight=interrupting_flight)
    after = _snapshot(out)
    assert {k: v for k, v in after.items() if not k.startswith(".staging-")} == before
    staged = [k for k in after if k.startswith(".staging-") and "/chunks/runs-" in k]
    assert staged, "the interrupted rerun's finished chunks are kept beside the earlier results"
    assert json.loads(next(v for k, v in after.items() if k.endswith("manifest.json")
                           and k.startswith(".staging-")))["state"] == "interrupted"
    # --resume finishes the rerun, which then replaces the earlier results
    fresh = run_campaign(SMALL, seed=9, jobs_count=1, out_dir=tmp_path / "fresh", progress=False)
    df = run_campaign(SMALL, seed=9, jobs_count=1, out_dir=out, progress=False, resume=True)
    assert_frame_equal(df, fresh)
    assert_frame_equal(pd.read_parquet(out / "runs.parquet"), fresh)
    assert not list(out.glob(".staging-*")) and not list(out.glob(".old-*"))
    assert json.loads((out / "manifest.json").read_text())["seed"] == 9
    ids = pd.concat([pd.read_parquet(f) for f in (out / "chunks").glob("runs-*.parquet")])["run_id"]
    assert sorted(ids) == list(range(16))           # the rerun's chunks, none of the earlier ones


# --- sizes: bounded memory, capped counts ----------------------------------------------------------

@pytest.mark.parametrize("flags", [["-n", "1000000000"], ["-n", "1e9"], ["--runs", "0-1000000000"],
                                   ["-n", "20000000", "--runs", "0,5"]])
def test_a_billion_runs_is_one_line_at_once(tmp_path, capsys, monkeypatch, flags):
    """Before: every target's inputs were drawn and held before anything was checked (gigabytes).
    Now the count is refused before any input is drawn (no memory), the output directory made
    or the campaign's backend opened."""
    out = tmp_path / "mc"
    opened = []
    monkeypatch.setattr(backends, "open_backend", lambda *args: opened.append(args))
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    rc = cli.main(["montecarlo", "--campaign", str(SMALL), "--out", str(out), *flags])
    lines, err = _err_lines(capsys)
    assert rc == 2 and len(lines) == 1 and "10,000,000" in lines[0] and "Traceback" not in err, err
    assert (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - rss0) * 1024 < 50e6
    assert not out.exists() and opened == []


def _peak_rss_after_chunks(tmp_path, n, chunks=3):
    """Start `montecarlo -n N --jobs 1` on the small campaign; its peak RSS [bytes] once `chunks`
    chunks are written; then Ctrl-C."""
    out = tmp_path / f"n{n}"
    proc = subprocess.Popen([sys.executable, "-m", "bellerophon", "montecarlo", "--campaign", str(SMALL),
                             "-n", str(n), "--jobs", "1", "--out", str(out)], env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + HANG_GUARD_S
        while time.monotonic() < deadline and len(list((out / "chunks").glob("runs-*.parquet"))) < chunks:
            time.sleep(0.01)
        assert len(list((out / "chunks").glob("runs-*.parquet"))) >= chunks, f"-n {n}: no chunks (a hang)"
        status = Path(f"/proc/{proc.pid}/status").read_text()
        return int(re.search(r"VmHWM:\s+(\d+) kB", status).group(1)) * 1024
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)


def test_ten_million_runs_start_at_once_with_the_memory_of_a_small_campaign(tmp_path):
    """Inputs are drawn per chunk and run ids are ranges: -n 10,000,000 (the cap) flies its first
    chunks as soon as -n 100 does, with the same peak memory (+ 50 MB). Before: 10^7 x 5 inputs
    were drawn first (an hour) and held."""
    small = _peak_rss_after_chunks(tmp_path, 100)
    big = _peak_rss_after_chunks(tmp_path, 10_000_000)
    assert big < small + 50e6, (small, big)


def test_run_sets_are_ranges():
    s = parse_runs("9,0-3,5,4,100-199")
    assert s.ranges == ((0, 6), (9, 10), (100, 200)) and len(s) == 107 and s.text() == "0-5,9,100-199"
    assert list(s.difference(RunSet([(2, 4), (100, 150)]))) == [0, 1, 4, 5, 9, *range(150, 200)]
    assert s.union(RunSet.of([6, 7, 8])).ranges == ((0, 10), (100, 200))
    np.testing.assert_array_equal(s.mask(np.array([-1, 0, 5, 6, 9, 99, 199, 200])),
                                  [False, True, True, False, True, False, True, False])
    assert 150 in s and 8 not in s and s.min() == 0 and s.max() == 199
    assert len(RunSet.first(10_000_000)) == 10_000_000 and len(RunSet.first(10_000_000).ranges) == 1


# --- history step and job count are checked up front ---------------------------------------------

@pytest.mark.parametrize("dt", ["1e-300", "1e-4", "0", "-1", "nan", "inf"])
def test_a_history_step_that_cannot_work_is_refused_up_front(tmp_path, capsys, dt):
    """Before: --history-dt 1e-4 preallocated 10 GB per run; 1e-300 made every run an error row
    and exited 0."""
    out = tmp_path / "mc"
    rc = cli.main(["montecarlo", "--campaign", str(SMALL), "-n", "2", "--jobs", "1", "--out", str(out),
                   "--history-dt", dt])
    lines, err = _err_lines(capsys)
    assert rc == 2 and len(lines) == 1 and "--history-dt" in lines[0], err
    if dt in ("1e-300", "1e-4"):
        assert "at least 0.0015 s" in lines[0] and "max_flight_time_s 3000" in lines[0]
    assert not out.exists()


def test_a_campaign_history_step_that_cannot_work_names_the_file(tmp_path):
    path = tmp_path / "c.toml"
    path.write_text(_small_text() + "\n[outputs]\nhistory_dt_s = 1e-9\n")
    with pytest.raises(InputError, match="outputs.history_dt_s: at least 0.0015 s") as info:
        run_campaign(path, jobs_count=1, out_dir=tmp_path / "mc", progress=False)
    assert info.value.file == str(path)


@pytest.mark.parametrize("jobs", ["0", "-2", "-1000"])
def test_jobs_zero_or_below_minus_one_is_refused(tmp_path, capsys, jobs):
    rc = cli.main(["montecarlo", "--campaign", str(SMALL), "-n", "2", "--jobs", jobs, "--out", str(tmp_path)])
    lines, err = _err_lines(capsys)
    assert rc == 2 and len(lines) == 1 and "--jobs" in lines[0] and "Traceback" not in err


def test_jobs_beyond_the_usable_cores_are_capped_with_one_line(tmp_path, capsys):
    """Before: --jobs 1000 started 1000 worker processes on a 2-core machine."""
    cores = usable_cores()
    assert cores == len(os.sched_getaffinity(0))
    setup = resolve(load_campaign(SMALL), RunOptions(jobs_count=1000))
    assert setup.workers == cores
    assert capsys.readouterr().err.strip() == (f"bellerophon: --jobs 1000 is more than the {cores} usable cores "
                                               f"of this machine; using {cores}")
    assert resolve(load_campaign(SMALL), RunOptions(jobs_count=-1)).workers == cores
    df = run_campaign(SMALL, jobs_count=1000, runs_count=4, out_dir=tmp_path, progress=False)
    assert len(df) == 4 and json.loads((tmp_path / "manifest.json").read_text())["jobs"] == cores


# --- the per-run time limit holds on every backend --------------------------------------------------

def test_a_crawling_run_stops_within_its_budget_in_process(tmp_path):
    """Before: with --jobs 1 the limit was only checked between flight phases (minutes apart)."""
    df = run_campaign(_crawl_campaign(tmp_path), jobs_count=1, out_dir=tmp_path / "mc", progress=False)
    assert df["status"].tolist() == ["orbit", "timeout", "timeout"]
    for reason in df["reason"].iloc[1:]:
        assert "wall-time limit of 1 s" in reason and 1.0 <= _spent(reason) < HANG_GUARD_S   # inside the burn


def test_a_crawling_run_stops_within_its_budget_on_dask(tmp_path):
    """Before: on a Dask worker the limit was only checked between flight phases."""
    distributed = pytest.importorskip("distributed")
    import logging
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster:
        df = run_campaign(_crawl_campaign(tmp_path), backend="dask", scheduler=cluster.scheduler_address,
                          out_dir=tmp_path / "mc", progress=False)
    assert df["status"].tolist() == ["orbit", "timeout", "timeout"]
    for reason in df["reason"].iloc[1:]:
        assert "wall-time limit of 1 s" in reason and 1.0 <= _spent(reason) < HANG_GUARD_S   # inside the burn


def test_a_stuck_nominal_does_not_hang_the_warm_up(tmp_path, capsys):
    """Before: each worker's warm-up flew the nominal with no time limit, so a crawling nominal
    held every worker for minutes. Now the warm-up has the campaign's budget, says so in one
    line, and the runs proceed, each timing out within its own budget."""
    vehicle = tmp_path / "slow"
    shutil.copytree(B1, vehicle)
    toml = (vehicle / "vehicle.toml").read_text()
    toml = re.sub(r"gnc_rate_powered_Hz = [0-9.]+", "gnc_rate_powered_Hz = 10000.0", toml)
    toml = re.sub(r"steps_per_tick_count = \d+", "steps_per_tick_count = 100", toml)
    (vehicle / "vehicle.toml").write_text(toml)
    path = tmp_path / "c.toml"
    path.write_text(f'[campaign]\nvehicle = {json.dumps(str(vehicle))}\nruns = 4\nseed = 1\nrun_timeout_s = 1.0\n')
    df = run_campaign(path, jobs_count=2, out_dir=tmp_path / "mc", progress=False, chunk_runs_count=1)
    assert (df["status"] == "timeout").all() and len(df) == 4
    assert all(1.0 <= _spent(reason) < HANG_GUARD_S for reason in df["reason"])
    assert "the nominal flight did not finish within the per-run limit of 1 s in the workers' warm-up" in \
        capsys.readouterr().err


# --- interruptions --------------------------------------------------------------------------------

def _start(args, cwd):
    return subprocess.Popen([sys.executable, "-m", "bellerophon", "montecarlo", *args], cwd=cwd, env=_env(),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, start_new_session=True)


def _wait_for(predicate, proc, timeout_s=60):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and proc.poll() is None and not predicate():
        time.sleep(0.002)
    assert proc.poll() is None, proc.stderr.read().decode()


def _signal_and_wait(proc, sig):
    """Send ``sig`` and wait for the process to end; TimeoutExpired after :data:`HANG_GUARD_S`
    (it waited for a crawling phase to end, or hangs)."""
    proc.send_signal(sig)
    proc.wait(HANG_GUARD_S)


def _kill(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()


@pytest.mark.parametrize("sig,status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_mid_campaign_exits_fast_keeps_chunks_and_resumes_identically(reference, tmp_path, sig, status):
    out = tmp_path / "mc"
    chunks = out / "chunks"
    proc = _start(["--campaign", str(SMALL), "--jobs", "1", "--out", str(out)], tmp_path)
    try:
        _wait_for(lambda: chunks.is_dir() and len(list(chunks.glob("runs-*.parquet"))) >= 2, proc)
        _signal_and_wait(proc, sig)
    finally:
        _kill(proc)
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.returncode == status, err
    assert "Traceback" not in err and f"finished chunks are kept in {chunks}" in err
    finished = sorted(chunks.glob("runs-*.parquet"))
    assert 2 <= len(finished) < 8
    assert json.loads((out / "manifest.json").read_text())["state"] == "interrupted"
    df = run_campaign(SMALL, jobs_count=1, out_dir=out, resume=True, progress=False)
    assert_frame_equal(df, reference[0])


def test_ctrl_c_stops_a_crawling_flight_in_process_at_once(tmp_path):
    """Before: Ctrl-C with --jobs 1 waited for the compiled flight phase to end (minutes)."""
    out = tmp_path / "mc"
    proc = _start(["--campaign", str(_crawl_campaign(tmp_path, timeout_s=600.0)), "--jobs", "1", "--out", str(out)],
                  tmp_path)
    try:
        _wait_for(lambda: len(list((out / "chunks").glob("runs-*.parquet"))) >= 1, proc)
        time.sleep(1.0)                                  # well inside run 1's crawl
        _signal_and_wait(proc, signal.SIGINT)
    finally:
        _kill(proc)
    proc.stderr.close()
    assert proc.returncode == 130
    assert len(list((out / "chunks").glob("runs-*.parquet"))) == 1


def _read_until_closed(stream, timeout_s):
    """Everything on ``stream`` up to its end; a stream still open ``timeout_s`` after the
    command ended means a worker process outlived it (holding the pipe): the test fails."""
    import select

    chunks, deadline = [], time.monotonic() + timeout_s
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            pytest.fail(f"stderr still open {timeout_s:g} s after the command ended: a worker outlived it")
        ready, _, _ = select.select([stream], [], [], left)
        if ready:
            data = os.read(stream.fileno(), 65536)
            if not data:
                return b"".join(chunks).decode()
            chunks.append(data)


def test_sigterm_during_start_up_leaves_the_manifest_interrupted(tmp_path):
    """Before: the manifest said 'running' while the workers warmed up, outside the part that
    records an interruption."""
    out = tmp_path / "mc"
    proc = _start(["--campaign", str(SMALL), "--jobs", "2", "--out", str(out)], tmp_path)
    try:
        _wait_for(lambda: (out / "manifest.json").exists(), proc)
        proc.send_signal(signal.SIGTERM)
        proc.wait(20)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    err = _read_until_closed(proc.stderr, 20.0)
    proc.stderr.close()
    assert proc.returncode == 143, err
    assert json.loads((out / "manifest.json").read_text())["state"] == "interrupted"
    assert "Traceback" not in err


# --- a full disk ------------------------------------------------------------------------------------

def test_a_full_disk_is_one_line_and_keeps_the_chunks(reference, tmp_path, capsys, monkeypatch):
    """Before: the OSError ended the command in a traceback."""
    import pyarrow.parquet as pq

    real, calls = pq.write_table, []

    def filling_up(*args, **kwargs):
        calls.append(1)
        if len(calls) > 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(*args, **kwargs)

    monkeypatch.setattr(pq, "write_table", filling_up)
    out = tmp_path / "mc"
    rc = cli.main(["montecarlo", "--campaign", str(SMALL), "--jobs", "1", "--out", str(out)])
    lines, err = _err_lines(capsys)
    assert rc == 1 and "Traceback" not in err, err
    assert lines[-1].startswith(f"bellerophon: error: cannot write {out / 'chunks'}/runs-")
    assert lines[-1].endswith(".parquet: No space left on device") and len(lines) == 1
    assert len(list((out / "chunks").glob("runs-*.parquet"))) == 2
    assert json.loads((out / "manifest.json").read_text())["state"] == "interrupted"
    monkeypatch.setattr(pq, "write_table", real)
    assert_frame_equal(run_campaign(SMALL, jobs_count=1, out_dir=out, resume=True, progress=False), reference[0])


# --- the Dask scheduler --------------------------------------------------------------------------

@pytest.fixture
def silent():
    """A listening socket that accepts connections and never answers."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen(64)
        yield s


def _connections(listener):
    """How many connections are waiting on ``listener`` (each accepted and closed)."""
    listener.setblocking(False)
    count = 0
    while True:
        try:
            listener.accept()[0].close()
        except BlockingIOError:
            return count
        count += 1


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:1", "not a url::", "tcp://no-such-host.invalid:8786",
                                     "silent"])
def test_an_unreachable_or_malformed_scheduler_fails_fast_in_one_line(tmp_path, capsys, silent, address):
    """Before: 30-60 s of retries, then tracebacks. Now one attempt: a closed port or a bad
    address is refused at once, a silent process after one connection (plus the probe) that
    waits CONNECT_TIMEOUT_S for a reply."""
    if address == "silent":
        address = f"tcp://127.0.0.1:{silent.getsockname()[1]}"
    rc = cli.main(["montecarlo", "--campaign", str(SMALL), "-n", "2", "--out", str(tmp_path / "mc"),
                   "--backend", "dask", "--scheduler", address])
    lines, err = _err_lines(capsys)
    assert rc == 2 and len(lines) == 1 and "--scheduler" in lines[0] and address in lines[0], err
    assert "Traceback" not in err and "Exception ignored" not in err
    assert not (tmp_path / "mc" / "manifest.json").exists()
    why = {"tcp://127.0.0.1:1": "cannot connect", "not a url::": "not an address",
           "tcp://no-such-host.invalid:8786": "cannot connect"}.get(address, "no Dask scheduler answered within")
    assert why in lines[0]
    assert _connections(silent) <= 2                    # the probe and the one request; no retries


def test_scheduler_without_dask_backend_is_one_line(tmp_path, capsys):
    rc = cli.main(["montecarlo", "--campaign", str(SMALL), "-n", "2", "--out", str(tmp_path / "mc"),
                   "--scheduler", "tcp://127.0.0.1:8786"])
    lines, err = _err_lines(capsys)
    assert rc == 2 and len(lines) == 1 and "--scheduler: only with --backend dask" in lines[0]


# --- what already worked -----------------------------------------------------------------------------

@pytest.mark.parametrize("change", ["seed", "n", "campaign text", "history step"])
def test_resume_refuses_another_seed_n_campaign_text_or_history_step(reference, tmp_path, change):
    out = tmp_path / "mc"
    shutil.copytree(reference[1], out)
    kwargs = {"jobs_count": 1, "out_dir": out, "resume": True, "progress": False}
    path, key = SMALL, {"seed": "seed", "n": "n", "campaign text": "campaign.sha256",
                        "history step": "history_dt_s"}[change]
    if change == "seed":
        kwargs["seed"] = 8
    elif change == "n":
        kwargs["runs_count"] = 17
    elif change == "history step":
        kwargs["history_dt_s"] = 10.0
    else:
        path = tmp_path / "small.toml"
        path.write_text(_small_text().replace("sigma = 0.02", "sigma = 0.03"))
    with pytest.raises(InputError, match=re.escape(f"{key}: the same value as this campaign to --resume it")):
        run_campaign(path, **kwargs)


def test_a_broken_chunk_is_flown_again(reference, tmp_path, capsys):
    out = tmp_path / "mc"
    shutil.copytree(reference[1], out)
    broken = sorted((out / "chunks").glob("runs-*.parquet"))[3]
    broken.write_bytes(broken.read_bytes()[:100])
    df = run_campaign(SMALL, jobs_count=1, out_dir=out, resume=True, progress=False)
    assert_frame_equal(df, reference[0])
    assert f"removing unreadable chunk {broken}" in capsys.readouterr().err
    assert json.loads((out / "manifest.json").read_text())["runs_flown_now"] == 2


def test_run_ids_from_python_are_checked_before_they_are_listed():
    class Huge:
        """10^12 run ids that fail the test if anything lists them."""
        def __len__(self):
            return 10**12

        def __iter__(self):
            pytest.fail("the run ids were listed before their count was checked")

    for ids in (range(10**12), Huge()):
        with pytest.raises(InputError, match="--runs: at most 10,000,000 run ids"):
            RunOptions(run_ids=ids)
    assert RunOptions(run_ids=range(5, 10)).run_ids == RunSet([(5, 10)])
    assert RunOptions(run_ids=[3, 1, 2, 2]).run_ids == RunSet([(1, 4)])
