"""Both notebooks run headless (nbclient) against small directories made here: the orbit-results
notebook on a synthetic campaign, the nominal-flight notebook on what ``bellerophon nominal`` just
wrote for a launcher and for an aircraft."""
import ast
import json
import shutil
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

from bellerophon import cli
from synthetic import make_campaign_dir, synthetic_flight, synthetic_summary

NOTEBOOKS = Path(__file__).resolve().parent.parent / "notebooks"
TRAJECTORIES = NOTEBOOKS.parent / "trajectories"


def _execute(name, cwd):
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "outputs not cleared"
    NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(cwd)}}).execute()
    return [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]


def _images(outputs):
    return sum("image/png" in o.get("data", {}) for o in outputs)


def test_orbit_results_notebook(tmp_path, monkeypatch):
    make_campaign_dir(tmp_path / "mc", n=80, history_runs=0)
    monkeypatch.setenv("BELLEROPHON_RUN_DIR", str(tmp_path / "mc"))
    outputs = _execute("orbit_results.ipynb", tmp_path)
    assert not [o for o in outputs if o.output_type == "error"]
    # periapsis, apoapsis, eccentricity, 3 Isp, final mass, 3 burnout masses, and the scatter
    assert _images(outputs) == 11


@pytest.mark.parametrize("vehicle, figures", [("b1", 5), ("rcam", 6)], ids=["launcher", "aircraft"])
def test_nominal_flight_notebook_draws_the_last_nominal_of_either_kind(tmp_path, monkeypatch, vehicle, figures):
    """Before: after an aircraft nominal (the README's sections in order) the notebook stopped at
    KeyError: 'speed_eci_m_per_s'. A launcher draws 4 time-history figures and an aircraft 5, each
    with its ground track."""
    out = tmp_path / "nominal"
    assert cli.main(["nominal", str(TRAJECTORIES / vehicle), "--no-plot", "--out", str(out)]) == 0
    monkeypatch.setenv("BELLEROPHON_NOMINAL_DIR", str(out))
    outputs = _execute("nominal_flight.ipynb", tmp_path)
    assert not [o for o in outputs if o.output_type == "error"]
    assert _images(outputs) == figures
    kind = "aircraft" if vehicle == "rcam" else "launcher"
    assert any(f": {kind}, " in o.get("text", "") for o in outputs if o.output_type == "stream")


@pytest.mark.parametrize("name", ["orbit_results.ipynb", "nominal_flight.ipynb"])
def test_notebooks_read_tables_and_reimplement_no_physics(name):
    source = "\n".join(c.source for c in nbformat.read(NOTEBOOKS / name, as_version=4).cells
                       if c.cell_type == "code")
    assert "bellerophon.core" not in source and "simulate" not in source and "run_nominal" not in source


def test_the_nominal_flight_notebook_imports_no_bellerophon_module():
    """It reads the tables with pandas and draws with matplotlib, so that moving a module of the
    package cannot break it."""
    imported = set()
    for cell in nbformat.read(NOTEBOOKS / "nominal_flight.ipynb", as_version=4).cells:
        if cell.cell_type == "code":
            code = "\n".join(line for line in cell.source.splitlines() if not line.startswith("%"))
            for node in ast.walk(ast.parse(code)):
                if isinstance(node, ast.Import):
                    imported |= {a.name for a in node.names}
                elif isinstance(node, ast.ImportFrom):
                    imported.add(node.module)
    assert imported and not [m for m in imported if m.split(".")[0] == "bellerophon"], imported


def _repository_copy(tmp_path):
    """A stand-in repository: pyproject.toml and notebooks/, as Jupyter sees them."""
    repo = tmp_path / "repo"
    (repo / "notebooks").mkdir(parents=True)
    shutil.copy(NOTEBOOKS.parent / "pyproject.toml", repo / "pyproject.toml")
    for nb in NOTEBOOKS.glob("*.ipynb"):
        shutil.copy(nb, repo / "notebooks" / nb.name)
    return repo


def _execute_in(repo, name):
    nb = nbformat.read(repo / "notebooks" / name, as_version=4)
    NotebookClient(nb, timeout=120, kernel_name="python3",
                   resources={"metadata": {"path": str(repo / "notebooks")}}).execute()
    return [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]


def test_default_directories_resolve_from_the_repository_root_when_jupyter_starts_in_notebooks(
        tmp_path, monkeypatch):
    monkeypatch.delenv("BELLEROPHON_RUN_DIR", raising=False)
    monkeypatch.delenv("BELLEROPHON_NOMINAL_DIR", raising=False)
    repo = _repository_copy(tmp_path)
    make_campaign_dir(repo / "out" / "montecarlo", n=40, history_runs=0)
    nominal = repo / "out" / "nominal"
    nominal.mkdir()
    synthetic_flight(t_end_s=60.0, dt_s=1.0).to_parquet(nominal / "history.parquet")
    (nominal / "summary.json").write_text(json.dumps(synthetic_summary()))
    assert _images(_execute_in(repo, "orbit_results.ipynb")) == 11
    assert _images(_execute_in(repo, "nominal_flight.ipynb")) == 5        # a launcher's figures


@pytest.mark.parametrize("name, command", [("orbit_results.ipynb", "bellerophon montecarlo -n 1000"),
                                           ("nominal_flight.ipynb", "bellerophon nominal")])
def test_a_missing_run_directory_says_which_command_makes_it(tmp_path, monkeypatch, name, command):
    monkeypatch.delenv("BELLEROPHON_RUN_DIR", raising=False)
    monkeypatch.delenv("BELLEROPHON_NOMINAL_DIR", raising=False)
    repo = _repository_copy(tmp_path)
    with pytest.raises(CellExecutionError) as e:
        _execute_in(repo, name)
    assert f'run "{command}" from the repository root first' in str(e.value)
    assert str(repo / "out") in str(e.value)
