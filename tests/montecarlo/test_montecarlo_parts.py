"""Parts of the Monte Carlo package that others build on: the one requirement parser (campaign
file and report), the stage count recorded in the manifest, the distribution registry (a new
distribution is one class), and what a worker process and the command line load: a worker flies
a chunk (sent as plain data, the vehicle with its tables) without pandas or pyarrow, the command
line parses its arguments without numba, pandas or scipy."""
import json
import os
import pickle
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import pandas as pd
import pytest

from bellerophon.report import reader
from bellerophon.errors import InputError
from bellerophon.montecarlo import distributions, load_campaign, run_campaign
from bellerophon.results.requirement import Requirement, parse_requirement
from bellerophon.montecarlo.sampling import draw_inputs, uniforms

REPO = Path(__file__).resolve().parents[2]
SMALL = REPO / "tests" / "data" / "small.toml"


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("mc")
    run_campaign(SMALL, jobs_count=1, out_dir=out, progress=False, run_ids=[0, 1, 2, 3])
    return out


def test_requirement_forms_all_parse_to_the_same_requirement():
    table = {"success_ratio": 0.99, "confidence_ratio": 0.9, "statuses": ["orbit"], "min": {"periapsis_alt_km": 320.0},
             "max": {"tvc_saturated_time_s": 5.0}}
    want = Requirement(0.99, 0.9, ("orbit",), {"periapsis_alt_km": 320.0}, {"tvc_saturated_time_s": 5.0})
    assert parse_requirement("c.toml", table, 3) == want
    written = dict(table, description="status orbit, periapsis_alt_km >= 320")
    assert parse_requirement("summary.json", written, 3, written=True) == want
    short = {"periapsis_min_km": 320.0, "success_rate": 0.99, "max": {"tvc_saturated_time_s": 5.0}}
    assert parse_requirement("manifest.json", short, 3, written=True) == want
    with pytest.raises(InputError, match="requirement.description: an unknown key"):
        parse_requirement("c.toml", written, 3)            # a campaign file has no description key


@pytest.mark.parametrize("bad,key", [({"success_ratio": 99.86}, "campaign.requirement.success_ratio"),
                                     ({"min": {"perigee_km": 300.0}}, "campaign.requirement.min.perigee_km"),
                                     ({"statuses": ["landed"]}, "campaign.requirement.statuses"),
                                     ({"min": {"periapsis_alt_km": "high"}}, "campaign.requirement.min.periapsis_alt_km")])
def test_the_report_checks_a_written_requirement_as_the_campaign_does(run_dir, tmp_path, bad, key):
    """The report used to take any number (99.86 as a probability) and any column name."""
    d = tmp_path / "mc"
    shutil.copytree(run_dir, d)
    manifest = json.loads((d / "manifest.json").read_text())
    manifest["campaign"]["requirement"] = bad
    (d / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(InputError) as info:
        reader.load_run_dir(d)
    assert info.value.file == str(d / "manifest.json") and info.value.key == key


def test_the_report_reads_the_stage_count_from_the_manifest(run_dir, tmp_path):
    manifest = json.loads((run_dir / "manifest.json").read_text())
    assert manifest["n_stages"] == 3
    runs = pd.read_parquet(run_dir / "runs.parquet")
    assert reader.stage_count(runs.columns, manifest) == 3
    two = [c for c in runs.columns if not c.endswith("stage3_s") and not c.endswith("stage3_kg")]
    assert reader.stage_count(two, manifest) == 3               # not guessed from the columns
    assert reader.stage_count(two) == 2                          # (what a manifest without it gets)
    d = tmp_path / "mc"
    shutil.copytree(run_dir, d)
    # a bound on a stage-3 output is valid for the 3 stages the manifest records
    manifest["campaign"]["requirement"] = {"min": {"periapsis_alt_km": 300.0, "isp_stage3_s": 200.0}}
    (d / "manifest.json").write_text(json.dumps(manifest))
    assert reader.load_run_dir(d).requirement.minimum == {"periapsis_alt_km": 300.0, "isp_stage3_s": 200.0}
    manifest["n_stages"] = 2
    (d / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(InputError, match="requirement.min.isp_stage3_s"):
        reader.load_run_dir(d)
    manifest["n_stages"] = "three"
    (d / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(InputError, match="n_stages"):
        reader.load_run_dir(d)


@pytest.fixture
def triangular():
    """A distribution added as one class, as a user would add it to distributions.py."""

    @distributions.register
    @dataclass(frozen=True)
    class Triangular:
        name: ClassVar[str] = "triangular"
        keys: ClassVar[frozenset] = frozenset({"half_width"}) | frozenset({"peak_ratio"})
        half_width: float
        peak_ratio: float = 0.5

        @classmethod
        def from_table(cls, file, i, table):
            w = distributions.where(i, table)
            hw = float(distributions.number(file, f"{w}.half_width",
                                            distributions.require(file, table, "half_width", w + "."), minimum=0.0))
            return cls(half_width=hw, peak_ratio=float(table.get("peak_ratio", 0.5)))

        def draw(self, u):              # inverse CDF of the triangle on [-hw, hw], mode at peak_ratio
            u, c = np.asarray(u, dtype=float), self.peak_ratio
            x = np.where(u < c, np.sqrt(u * c), 1.0 - np.sqrt((1.0 - u) * (1.0 - c)))
            return self.half_width * (2.0 * x - 1.0)

        def describe(self):
            return f"triangular on +-{self.half_width:g}"

    yield Triangular
    del distributions.REGISTRY["triangular"]


def test_a_new_distribution_is_one_class(tmp_path, triangular):
    path = tmp_path / "c.toml"
    path.write_text(SMALL.read_text().replace('"../../trajectories/b1"', json.dumps(str(REPO / "trajectories/b1")))
                    + '\n[[dispersion]]\npath = "environment.wind_north_offset_m_per_s"\ndist = "triangular"\n'
                      'half_width = 4.0\npeak_ratio = 0.25\n')
    c = load_campaign(path)
    d = c.dispersions[-1]
    assert isinstance(d.distribution, triangular) and d.describe().startswith("dispersed environment.wind_north")
    values = draw_inputs(c)["environment.wind_north_offset_m_per_s"].to_numpy()
    u = uniforms(c.seed, range(1, c.runs), d.path)
    np.testing.assert_array_equal(values[1:], d.nominal + triangular(4.0, 0.25).draw(u))
    bad = path.read_text().replace("peak_ratio = 0.25", "sigma = 1.0")
    path.write_text(bad)
    with pytest.raises(InputError, match=r"\.sigma: not a parameter of dist = 'triangular'"):
        load_campaign(path)


def _python(code, stdin=b""):
    out = subprocess.run([sys.executable, "-c", code], input=stdin, capture_output=True, cwd=REPO, check=True)
    return out.stdout


def test_a_worker_process_flies_a_chunk_without_pandas_or_pyarrow():
    from bellerophon.montecarlo.worker import FlightOptions, input_columns, run_chunk

    campaign = load_campaign(SMALL)
    inputs = draw_inputs(campaign, [0, 3, 5])
    overrides = [campaign.overrides(row) if r else {} for r, row in zip(inputs.index, inputs.to_dict("records"))]
    call = (campaign.vehicle, input_columns(inputs), overrides, FlightOptions(dof=3, budget_s=60.0))
    here, _ = run_chunk(*call)
    code = ("import pickle, sys; from bellerophon.montecarlo.worker import run_chunk; "
            "columns, history = run_chunk(*pickle.loads(sys.stdin.buffer.read())); "
            "sys.stdout.buffer.write(pickle.dumps((columns, history, [m for m in ('pandas', 'pyarrow') if m in sys.modules])))")
    there, history, loaded = pickle.loads(_python(code, pickle.dumps(call)))
    assert loaded == [] and history is None
    assert list(there) == list(here) and there["status"] == here["status"]
    for c in here:
        if isinstance(here[c], np.ndarray):
            assert here[c].tobytes() == there[c].tobytes(), c


def test_the_command_line_parses_its_arguments_without_the_flight_stack():
    code = ("import sys; from bellerophon import cli; cli._parser()[0].parse_args(['montecarlo', '-n', '10']); "
            "print(' '.join(m for m in ('numba', 'numpy', 'pandas', 'scipy', 'pyarrow', 'matplotlib') if m in sys.modules))")
    assert _python(code).decode().strip() == ""


def test_the_in_flight_marker_holds_the_last_run_only(tmp_path):
    """The marker is rewritten in place (one descriptor per process): a shorter line leaves nothing
    of a longer one, and a marker removed meanwhile is made again."""
    from bellerophon.montecarlo.crash import Marker, crashed

    marker = Marker(tmp_path)
    path = next(tmp_path.glob(".inflight-*"))
    marker.set(1234567)
    marker.set(8, "timeout")
    assert path.read_text() == "8 timeout\n"
    marker.set(None)
    assert path.read_text() == ""
    path.unlink()
    Marker(tmp_path).set(5)
    assert path.read_text() == "5\n" and crashed(tmp_path) == {}          # this process is alive


@pytest.mark.parametrize("quiet", [False, True])
def test_the_resource_tracker_of_a_stopped_pool_writes_nothing_to_stderr(quiet):
    """The teardown race the command line hides (backends.quiet_resource_tracker): a semaphore
    registered with loky's resource tracker but already gone when the tracker exits. Without the
    filter the tracker writes its two warnings to the command's stderr; with it, nothing."""
    code = (f"from bellerophon.montecarlo import backends\nif {quiet}: backends.quiet_resource_tracker()\n"
            "from joblib.externals.loky.backend import resource_tracker\nresource_tracker.ensure_running()\n"
            "resource_tracker.register('/bellerophon-test-gone', 'semlock')\n")
    # the tracker outlives the parent for a moment; its stderr is the pipe, so run() waits for it.
    # Any campaign this test process ran has set the filter in its environment: start without it.
    env = {k: v for k, v in os.environ.items() if k != "PYTHONWARNINGS"}
    err = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO, check=True,
                         timeout=60, env=env).stderr
    assert (err == "") == quiet, err
    if not quiet:
        assert "leaked semlock" in err and "FileNotFoundError" in err


def test_a_campaign_on_local_workers_does_not_compile_or_load_numba_in_its_parent(tmp_path):
    """The parent of a ``--jobs 2`` campaign reads, samples, dispatches and writes; the flights,
    and with them numba and the compiled core (0.4 s to import), live in the workers only."""
    code = ("import sys; from bellerophon.cli import main; "
            f"status = main(['montecarlo', '--campaign', {str(SMALL)!r}, '-n', '4', '--jobs', '2', '--dof', '3', "
            f"'--out', {str(tmp_path / 'mc')!r}]); "
            "print(status, ' '.join(m for m in ('numba', 'bellerophon.flight.simulate') if m in sys.modules))")
    status, *loaded = _python(code).decode().split("\n")[-2].split(" ")
    assert status in ("0", "1") and loaded == [""]


@pytest.mark.parametrize("argv", [["montecarlo", "-n", "abc"], ["montecarlo", "--dof", "4"],
                                  ["sweep", "--param", "stage1.isp_vac_s=270:290:3", "--dof", "5"]])
def test_a_flag_that_does_not_parse_is_refused_before_any_worker_starts(argv):
    """The workers start first (to import while the campaign loads), and a refusal then waits for
    them (about a second); a flag that does not parse is refused before that."""
    code = ("import sys; from bellerophon.cli import main; "
            f"status = main({argv!r}); "
            "print(status, 'joblib.externals.loky.reusable_executor' in sys.modules)")
    assert _python(code).decode().split() == ["2", "False"]
