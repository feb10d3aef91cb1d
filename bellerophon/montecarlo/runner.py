"""Monte Carlo campaigns: draw -> fly -> land each chunk -> assemble the tables.

1. The campaign is loaded and checked (:func:`bellerophon.montecarlo.campaign.load_campaign`) and
   the run options against it (:class:`RunOptions`, :func:`resolve`): any problem is one
   ``InputError`` before anything runs or is written.
2. The output directory is locked, the backend opened (:mod:`~bellerophon.montecarlo.backends`),
   and the run's directory chosen: a staging directory beside earlier results, so that they are
   replaced only when the new run is complete (:mod:`~bellerophon.montecarlo.outdir`); ``--resume``
   continues the run under way if its manifest matches (:mod:`~bellerophon.montecarlo.manifest`)
   and flies only the run ids no finished chunk holds.
3. The run ids still to fly are cut into chunks lazily; each chunk's inputs are drawn when it is
   dispatched (:func:`bellerophon.montecarlo.sampling.draw_inputs`, a pure function of seed, run id
   and path, so the values are those of one draw of the whole campaign) and flown by a worker
   (:func:`bellerophon.montecarlo.worker.run_chunk`). Memory is bounded by the chunks in flight.
4. Each chunk that comes back is written to ``chunks/`` atomically, stamped with the campaign
   (:mod:`~bellerophon.montecarlo.chunks`); only the first :data:`ASSEMBLED_FROM_MEMORY` runs'
   columns are also kept in memory, for the assembly. An interruption
   (Ctrl-C, SIGTERM, SIGKILL, a full disk) loses at most the chunks in flight. A worker process
   that dies is handled by :mod:`~bellerophon.montecarlo.crash`.
5. ``runs.parquet`` / ``runs.csv`` / ``inputs.parquet`` are assembled from the chunks, sorted by
   ``run_id``, so the table is the same whatever the jobs, backend, chunking, resume or ``--runs``
   subset; then ``errors.txt`` (tracebacks of runs that raised), the optional ``history.parquet``
   (long format), the products of :attr:`RunOptions.products` (a sweep's figures), ``summary.json``
   (:mod:`~bellerophon.results.stats`) and the final manifest.

Failures are rows (:mod:`~bellerophon.montecarlo.worker`): ``error``, ``non_finite``, ``timeout``.
"""
from __future__ import annotations

import contextlib
import dataclasses
import math
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bellerophon import rundir, signals
from bellerophon.errors import InputError
from bellerophon.montecarlo import backends, crash, manifest, outdir
from bellerophon.montecarlo.campaign import Campaign, load_campaign
from bellerophon.montecarlo.chunks import CHUNK_DIR, assemble_history, assemble_runs, finished_chunks, write_chunk
from bellerophon.montecarlo.runset import MAX_RUNS, RunSet, check_count
from bellerophon.montecarlo.sampling import LHS_MAX_RUNS, draw_inputs
from bellerophon.montecarlo.worker import FlightOptions, chunk_columns, input_columns, numeric_columns, run_chunk
from bellerophon.progress import Progress
from bellerophon.tables import write_json, write_parquet, write_text

BACKENDS = ("loky", "dask")
ASSEMBLED_FROM_MEMORY = 20_000
"""Runs flown now whose chunks are also kept in memory (20 MB at most), so that assembling the
tables reads back only the others' files (a 1000-run 3DOF campaign: 0.2 s less)."""
DOFS = (3, 6)
"""Degrees of freedom a flight may have: 3 (point mass) or 6 (rigid body)."""


def _is_int(v):
    return isinstance(v, (int, np.integer)) and not isinstance(v, bool)


@dataclass(frozen=True)
class RunOptions:
    """How to run a campaign (each field overrides the campaign's own setting when given).

    Checked on construction: a bad value is an InputError naming the command-line flag.
    """

    runs_count: int | None = None
    """Number of runs (``-n``; at most :data:`~bellerophon.montecarlo.runset.MAX_RUNS`)."""
    seed: int | None = None
    """Master seed (``--seed``)."""
    jobs_count: int = -1
    """Worker processes (``--jobs``): -1 = every usable core, 1 = in this process; capped at the
    usable cores."""
    out_dir: str | Path | None = None
    """Output directory (``--out``); None: a temporary directory, removed at the end."""
    resume: bool = False
    """Fly only the runs that no finished chunk in ``out_dir`` holds (``--resume``)."""
    run_ids: RunSet | None = None
    """Fly only these run ids (``--runs``; any iterable of ints is turned into a RunSet)."""
    backend: str = "loky"
    """``loky`` (local processes) or ``dask`` (``--backend``)."""
    scheduler: str | None = None
    """Dask scheduler address, ``tcp://HOST:PORT`` (``--scheduler``; with ``backend="dask"``)."""
    history_dt_s: float | None = None
    """Also write ``history.parquet`` at this sample interval [s] (``--history-dt``)."""
    run_timeout_s: float | None = None
    """Wall-time budget of one flight [s] (``--run-timeout``; inf: none)."""
    progress: bool = True
    """Draw a progress bar on stderr."""
    chunk_runs_count: int | None = None
    """Runs per chunk (default: the campaign's ``chunk_runs_count``, else guided,
    :func:`bellerophon.montecarlo.backends.plan_chunks`)."""
    flight: object = None
    """``flight(vehicle, history_dt=, wall_budget_s=[, dof=]) -> FlightResult``, a module-level
    function the workers can import (default :func:`bellerophon.flight.simulate.run_flight`; for
    tests)."""
    dof: int = 6
    """Degrees of freedom of every flight (``--dof``): 6 (rigid body) or 3 (point mass). Recorded
    in the manifest; a resume with another dof is refused."""
    products: object = None
    """``products(table, run_dir, summary) -> [file name, ...]``: called in this process once the
    tables are written, before ``summary.json`` and the final manifest; it writes further files
    into ``run_dir`` (plain names, e.g. a sweep's figures), which are moved into ``out_dir`` with
    the tables and listed in the manifest's ``files``, and may add keys to ``summary`` (the dict
    then written as ``summary.json``)."""

    def __post_init__(self):
        n = self.runs_count
        if n is not None:
            if not _is_int(n) or n < 1:
                raise InputError(None, "-n", f"a number of runs >= 1, got {n!r}")
            check_count(int(n), "-n")
        if self.seed is not None and (not _is_int(self.seed) or self.seed < 0):
            raise InputError(None, "--seed", f"an integer >= 0, got {self.seed!r}")
        if not _is_int(self.jobs_count) or not (self.jobs_count >= 1 or self.jobs_count == -1):
            raise InputError(None, "--jobs", f"a number of worker processes >= 1, or -1 for every usable core, "
                             f"got {self.jobs_count!r}")
        if self.backend not in BACKENDS:
            raise InputError(None, "--backend", f"loky or dask, got {self.backend!r}")
        if self.scheduler and self.backend != "dask":
            raise InputError(None, "--scheduler", "only with --backend dask (the scheduler of a Dask cluster)")
        if not _is_int(self.dof) or self.dof not in DOFS:
            raise InputError(None, "--dof", f"3 (point mass) or 6 (rigid body), got {self.dof!r}")
        if self.products is not None and not callable(self.products):
            raise InputError(None, "products", f"a function (table, run_dir, summary) -> file names, got {self.products!r}")
        if self.resume and self.out_dir is None:
            raise InputError(None, "--resume", "an output directory to resume (--out)")
        h = self.history_dt_s
        if h is not None and not (isinstance(h, (int, float)) and math.isfinite(h) and h > 0):
            raise InputError(None, "--history-dt", f"a positive, finite number of seconds, got {h!r}")
        t = self.run_timeout_s
        if t is not None and not (isinstance(t, (int, float)) and t > 0):
            raise InputError(None, "--run-timeout", f"a positive number of seconds (inf: no limit), got {t!r}")
        c = self.chunk_runs_count
        if c is not None and (not _is_int(c) or c < 1):
            raise InputError(None, "chunk_runs_count", f"a number of runs >= 1, got {c!r}")
        ids = self.run_ids
        if ids is not None and not isinstance(ids, RunSet):
            if hasattr(ids, "__len__"):
                check_count(len(ids), "--runs", "run ids")       # before listing them
            if isinstance(ids, range) and ids.step == 1:
                ids = RunSet([(ids.start, ids.stop)])
            else:
                ids = RunSet.of(np.asarray(list(ids), dtype=np.int64))
            check_count(len(ids), "--runs", "run ids")
            object.__setattr__(self, "run_ids", ids)


@dataclass(frozen=True)
class Setup:
    """A campaign with the options applied and checked against it: what one run needs."""

    campaign: Campaign
    target: RunSet
    history_dt_s: float | None
    budget_s: float | None
    backend: str
    scheduler: str | None
    workers: int
    chunk_runs_count: int | None
    files: dict
    """{input file: SHA-256} (:func:`bellerophon.montecarlo.manifest.input_files`)."""
    flight: object = None
    dof: int = 6
    products: object = None

    @property
    def stamp(self):
        return manifest.stamp(self.campaign, self.history_dt_s, self.files, self.dof)


def resolve(campaign, options):
    """The :class:`Setup` of ``campaign`` under ``options``; InputError for what the options alone
    could not check (run ids beyond the campaign, the history interval against the vehicle's
    ``max_flight_time_s``, the LHS run cap, a grid's run count, ``dof=3`` for a flight function
    without it)."""
    from bellerophon.flight.history import check_history_dt
    from bellerophon.montecarlo.worker import accepts_dof

    if campaign.sampling == "grid" and options.runs_count is not None and options.runs_count != campaign.runs:
        raise InputError(None, "-n", f"no run count for a grid: its {campaign.runs:,} runs (the nominal and every "
                         "grid point) follow from its axes")
    if options.dof != 6 and not accepts_dof(options.flight):
        raise InputError(None, "--dof", f"6 with this flight function (it has no point-mass mode: no dof keyword), "
                         f"got {options.dof}")
    if options.runs_count is not None:
        campaign = campaign.replace(runs=int(options.runs_count))
    if options.seed is not None:
        campaign = campaign.replace(seed=int(options.seed))
    if campaign.sampling == "lhs" and campaign.runs > LHS_MAX_RUNS:
        raise InputError(None, "-n", f"at most {LHS_MAX_RUNS:,} runs with sampling = 'lhs' (a Latin hypercube keeps "
                         f"one permutation of all runs per dispersion), got {campaign.runs:,}")
    target = options.run_ids if options.run_ids is not None else RunSet.first(campaign.runs)
    if not target:
        raise InputError(None, "--runs", "at least one run id")
    if target.min() < 0 or target.max() >= campaign.runs:
        bad = target.min() if target.min() < 0 else target.max()
        raise InputError(None, "--runs", f"run ids between 0 and {campaign.runs - 1}, got {bad}")
    if options.history_dt_s is not None:
        history_dt, key, file = float(options.history_dt_s), "--history-dt", None
    else:
        history_dt, key, file = campaign.history_dt_s, "outputs.history_dt_s", campaign.source
    try:
        check_history_dt(history_dt, campaign.vehicle.flight_time_limit_s, key=key)
    except InputError as err:
        raise InputError(file, key, err.expected) from None
    budget = campaign.run_timeout_s if options.run_timeout_s is None else float(options.run_timeout_s)
    budget = None if budget is None or math.isinf(budget) else budget
    workers = backends.workers_for(options.jobs_count, options.scheduler)
    return Setup(campaign=campaign, target=target, history_dt_s=history_dt, budget_s=budget,
                 backend=options.backend, scheduler=options.scheduler, workers=workers,
                 chunk_runs_count=options.chunk_runs_count or campaign.chunk_runs,
                 files=manifest.input_files(campaign), flight=options.flight, dof=options.dof,
                 products=options.products)


def run_campaign(campaign_or_path, options=None, /, **settings):
    """Run (or resume) a Monte Carlo campaign and return its runs table.

    Parameters
    ----------
    campaign_or_path : Campaign or str or Path
        A loaded campaign or a campaign TOML file.
    options : RunOptions, optional
        How to run it (default ``RunOptions()``).
    **settings
        :class:`RunOptions` fields that replace those of ``options`` (``runs_count=16``,
        ``jobs_count=1``, ``out_dir=...``).

    Returns
    -------
    pandas.DataFrame
        One row per run, sorted by ``run_id``: run_id, status, reason, success, failure_mode, the
        dispersed inputs (named by their dotted paths), then ``schema.summary_columns``.
    """
    t_start = time.perf_counter()
    options = dataclasses.replace(options or RunOptions(), **settings)
    if not isinstance(campaign_or_path, Campaign):
        campaign_or_path = load_campaign(campaign_or_path, extra_columns=getattr(options.flight, "extra_columns", ()))
    campaign = campaign_or_path
    setup = resolve(campaign, options)
    if options.out_dir is None:
        with tempfile.TemporaryDirectory(prefix="bellerophon-mc-") as tmp:
            return _Run(setup, Path(tmp), False, options.progress, t_start).go()
    from bellerophon.tables import prepare_out_dir
    return _Run(setup, prepare_out_dir(options.out_dir), options.resume, options.progress, t_start).go()


class _Run:
    """One run of a campaign into one output directory."""

    def __init__(self, setup, out, resume, progress, t_start):
        self.setup, self.out, self.resume, self.progress, self.t_start = setup, out, resume, progress, t_start
        self.campaign = setup.campaign
        self.numeric = numeric_columns(self.campaign.vehicle.n_stages, setup.flight)
        self.run_dir = None
        self.stems, self.done, self.flown_now = [], RunSet(), 0
        self.landed = {}                 # stem -> columns of the chunks kept for the assembly
        self.products = []

    def go(self):
        s = self.setup
        with rundir.locked(self.out):
            if self.resume:
                self.run_dir = outdir.resume_dir(self.out)
                manifest.check_resume(self.run_dir / "manifest.json", self.campaign, s.history_dt_s, s.files, s.dof)
                finished = finished_chunks(self.run_dir / CHUNK_DIR, s.stamp)
                self.stems, self.done = list(finished), RunSet.union_of(finished.values())
            todo = s.target.difference(self.done)
            kind, workers, scheduler = (s.backend, s.workers, s.scheduler) if todo else ("loky", 1, None)
            warm = FlightOptions(origin=self.campaign.source, history_dt_s=s.history_dt_s, budget_s=s.budget_s,
                                 flight=s.flight, dof=s.dof)
            with backends.open_backend(kind, workers, scheduler, self.campaign.vehicle, warm) as pool:
                if not self.resume:           # only now: the backend is up, the run is under way
                    self.run_dir = outdir.new_run_dir(self.out)
                with self._recording_interruption():
                    self._fly_all(todo, pool, warm)
            with self._recording_interruption():
                table = self._assemble()
            outdir.finish(self.out, self.run_dir, self.products)
        return table

    @contextlib.contextmanager
    def _recording_interruption(self):
        """Whatever stops the run (Ctrl-C, SIGTERM, a full disk, a crash) leaves the manifest
        saying ``interrupted``, with the finished chunks kept for ``--resume``."""
        try:
            yield
        except BaseException:
            with contextlib.suppress(Exception):
                self._write_manifest("interrupted", {"runs_finished": len(self.done)})
            raise

    def _fly_all(self, todo, pool, warm):
        """Fly ``todo`` (a RunSet) on ``pool``, after the workers' warm-up."""
        chunks = self.run_dir / CHUNK_DIR
        self.pool = pool
        self.opts = dataclasses.replace(warm, marker_dir=str(chunks) if pool.local_processes else None)
        try:
            chunks.mkdir(exist_ok=True)
            self._write_manifest("running")
            if todo and "timeout" in pool.warm_up(self.campaign.vehicle, warm):
                print(f"bellerophon: warning: the nominal flight did not finish within the per-run limit of "
                      f"{warm.budget_s:g} s in the workers' warm-up; the runs proceed, each within its own "
                      "limit", file=sys.stderr)
            total = len(self.setup.target)
            with Progress(total=total, initial=total - len(todo), enabled=self.progress) as self.bar:
                self._fly(todo)
        finally:
            if pool.local_processes:
                crash.clear_markers(chunks)

    # --- draw -> fly -> land ---------------------------------------------------------------------

    def _call(self, ids):
        """The worker call for one chunk: its inputs drawn now, in this process."""
        from joblib import delayed

        inputs = draw_inputs(self.campaign, ids)
        overrides = [self.campaign.overrides(row) if r != 0 else {}
                     for r, row in zip(inputs.index.tolist(), inputs.to_dict("records"))]
        return delayed(run_chunk)(self.campaign.vehicle, input_columns(inputs), overrides, self.opts)

    def _fly(self, todo):
        """Fly ``todo`` (a RunSet), landing each chunk as it comes back; a dead worker process is
        contained (:mod:`bellerophon.montecarlo.crash`) and the rest flies again."""
        from joblib.externals.loky.process_executor import BrokenProcessPool

        remaining = todo
        while remaining:
            calls = (self._call(ids) for ids in
                     backends.plan_chunks(remaining, self.setup.chunk_runs_count, self.setup.workers))
            stream = self.pool.stream(calls)
            try:
                for columns, history in stream:
                    self._land(columns, history)
                    signals.check()             # an interruption a destructor swallowed
                remaining = RunSet()
            except BrokenProcessPool:
                remaining = remaining.difference(self.done)
                if not self._contain(remaining):
                    raise
                remaining = remaining.difference(self.done)
            finally:
                if hasattr(stream, "close"):
                    stream.close()

    def _land(self, columns, history):
        """Write one finished chunk (:func:`~bellerophon.montecarlo.worker.chunk_columns`); keep only
        its stem and the run ids it holds."""
        stem = write_chunk(self.run_dir / CHUNK_DIR, columns, history, self.setup.stamp)
        self.stems.append(stem)
        ids = columns["run_id"]
        if self.flown_now + len(ids) <= ASSEMBLED_FROM_MEMORY:
            self.landed[stem] = columns
        self.done = self.done.union(RunSet.of(ids))
        self.flown_now += len(ids)
        self.bar.update(len(ids))

    def _land_rows(self, rows):
        ids = sorted(int(r["run_id"]) for r in rows)
        self._land(chunk_columns(rows, input_columns(draw_inputs(self.campaign, ids)), self.numeric), None)

    def _contain(self, remaining):
        """A worker process died: record the runs it explains, or fly the suspects alone.
        False when nothing explains the death (then it is re-raised)."""
        marker_dir = self.opts.marker_dir
        if marker_dir is None:
            return False
        dead = {r: note for r, note in crash.crashed(marker_dir).items() if r in remaining}
        rows = crash.explained(dead, self.setup.budget_s, self.numeric)
        if rows:                        # the death is explained: the others simply fly again
            self._land_rows(rows)
            return True
        if not dead:
            return False
        suspects = sorted(dead)
        print(f"bellerophon: warning: a worker process died; flying run(s) {', '.join(map(str, suspects))} "
              "alone to find the cause", file=sys.stderr)
        for result in crash.isolated(suspects, self._call, marker_dir, self.setup.workers,
                                     self.setup.budget_s, self.numeric):
            if isinstance(result, list):
                self._land_rows(result)
            else:
                self._land(*result)
        return True

    # --- files -------------------------------------------------------------------------------------

    def _write_manifest(self, state, extra=None):
        write_json(manifest.manifest(self.campaign, self.setup, state, extra), self.run_dir / "manifest.json")

    def _assemble(self):
        from bellerophon.results.stats import summarize

        s, d = self.setup, self.run_dir
        table, tracebacks = assemble_runs(d / CHUNK_DIR, self.stems, s.target, self.campaign, self.numeric,
                                          self.landed)
        write_parquet(table, d / "runs.parquet")
        write_text(table.to_csv(index=False), d / "runs.csv")
        write_parquet(table[["run_id", *self.campaign.columns]], d / "inputs.parquet")
        if tracebacks:
            write_text("".join(f"--- run {r} ---\n{tb}\n" for r, tb in sorted(tracebacks.items())), d / "errors.txt")
        if s.history_dt_s is not None:
            assemble_history(d / CHUNK_DIR, self.stems, s.target, d / "history.parquet")
        elapsed = time.perf_counter() - self.t_start
        summary = summarize(table, self.campaign, elapsed_s=elapsed)
        summary["output_dir"] = str(self.out)
        summary["runs_flown_now"] = self.flown_now
        summary["dof"] = s.dof
        if s.products is not None:
            self.products = [str(f) for f in s.products(table, d, summary)]
        write_json(summary, d / "summary.json")
        self._write_manifest("complete", {"runs_flown_now": self.flown_now, "elapsed_s": elapsed,
                                          "files": [f for f in outdir.OUTPUT_FILES if (d / f).exists()]
                                          + [f for f in self.products if (d / f).exists()]})
        return table


__all__ = ["MAX_RUNS", "RunOptions", "Setup", "resolve", "run_campaign"]
