"""Parameter sweeps (``bellerophon sweep``): the grid, the physics along an axis, the 2-D table
and contour map, resume after an interruption, bad flags, and the flights' dof in the manifest.

Grids are small (at most 3 x 2 points of the real B1 flight, ``--jobs 1``) to keep the suite short.
"""
import contextlib
import io
import json
import struct
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from pandas.testing import assert_frame_equal

from bellerophon import cli
from bellerophon.errors import InputError
from bellerophon.montecarlo import run_campaign
from bellerophon.montecarlo.runner import RunOptions
from bellerophon.montecarlo.sampling import draw_inputs, grid_indices
from bellerophon.commands.sweep import write_figures
from bellerophon.studies.sweep import MAX_POINTS, run_sweep, sweep_campaign

GRID_2D = ["stage3.inert_mass_kg=2.5:4.5:3", "stage1.isp_vac_s=270:290:2"]
"""3 x 2 points: stage 3 at 2.5 kg reaches orbit, at 3.5 and 4.5 kg it does not (B1 nominal 2.96 kg)."""


def _png_size(path):
    data = Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    return struct.unpack(">II", data[16:24])


def _sweep_args(out, params=GRID_2D, *more):
    return ["sweep", *[a for p in params for a in ("--param", p)], "--jobs", "1", "--out", str(out), *more]


@pytest.fixture(scope="module")
def grid_2d(tmp_path_factory):
    """The 3 x 2 sweep flown once through the command line: (exit status, stdout, output dir)."""
    out = tmp_path_factory.mktemp("sweep2d")
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = cli.main(_sweep_args(out, GRID_2D, "--plot", "periapsis_alt_km", "--plot", "apoapsis_alt_km",
                                  "--requirement-min", "periapsis_alt_km=700"))
    return rc, buf.getvalue(), out


# --- the grid ------------------------------------------------------------------------------------

def test_grid_is_row_major_with_the_nominal_first_and_exact_endpoints():
    c = sweep_campaign(None, GRID_2D)
    assert c.sampling == "grid" and c.runs == 3 * 2 + 1
    assert c.columns == ["stage3.inert_mass_kg", "stage1.isp_vac_s"]
    inputs = draw_inputs(c)
    assert inputs.index.tolist() == list(range(7))
    assert inputs.loc[0].tolist() == [2.96, 280.0]                   # run 0: the vehicle file's values
    np.testing.assert_array_equal(inputs.loc[1:].to_numpy(),          # the last axis varies fastest
                                  [[2.5, 270.0], [2.5, 290.0], [3.5, 270.0], [3.5, 290.0], [4.5, 270.0], [4.5, 290.0]])
    assert_frame_equal(draw_inputs(c, [5, 0, 2]), inputs.loc[[5, 0, 2]])     # a row is the same in any chunk
    i, j = grid_indices((3, 2), [1, 2, 6])
    assert i.tolist() == [0, 0, 2] and j.tolist() == [0, 1, 1]
    # endpoints are exactly START and STOP, even where the step is not a binary fraction
    axis = sweep_campaign(None, ["environment.density_scale=0.1:0.7:7"]).dispersions[0]
    assert axis.points[0] == 0.1 and axis.points[-1] == 0.7 and len(axis.points) == 7
    np.testing.assert_allclose(np.diff(axis.points), 0.1, rtol=1e-12)
    # an integer key is flown as integers
    ticks = sweep_campaign(None, ["simulation.steps_per_tick_count=1:3:3"])
    row = draw_inputs(ticks).loc[3]
    assert ticks.overrides(row) == {"simulation.steps_per_tick_count": 3}
    assert isinstance(ticks.overrides(row)["simulation.steps_per_tick_count"], int)
    # the run count follows from the axes: -n is refused
    with pytest.raises(InputError, match="-n: no run count for a grid"):
        run_campaign(c, runs_count=3, jobs_count=1, progress=False)


def test_fixed_overrides_apply_to_every_run_and_are_part_of_the_campaign():
    plain = sweep_campaign(None, ["stage1.isp_vac_s=270:290:2"])
    fixed = sweep_campaign(None, ["stage1.isp_vac_s=270:290:2"], ["stage3.inert_mass_kg=3.1"])
    assert fixed.vehicle.get("stage3.inert_mass_kg") == 3.1 and plain.vehicle.get("stage3.inert_mass_kg") == 2.96
    assert fixed.sha256 != plain.sha256                   # a resume with other --set values is refused
    assert '"stage3.inert_mass_kg" = 3.1' in fixed.text
    again = sweep_campaign(None, ["stage1.isp_vac_s=270:290:2"], ["stage3.inert_mass_kg=3.1"])
    assert again.sha256 == fixed.sha256


# --- physics along one axis ---------------------------------------------------------------------

def test_periapsis_rises_monotonically_with_stage1_isp(tmp_path):
    c = sweep_campaign(None, ["stage1.isp_vac_s=270:290:5"])
    df = run_sweep(c, ["periapsis_alt_km"], jobs_count=1, out_dir=tmp_path, progress=False, draw=write_figures)
    assert df["run_id"].tolist() == list(range(6))
    grid = df[df.run_id > 0]
    assert grid["stage1.isp_vac_s"].tolist() == [270.0, 275.0, 280.0, 285.0, 290.0]
    assert (grid["status"] == "orbit").all()
    hp = grid["periapsis_alt_km"].to_numpy()
    assert np.all(np.diff(hp) > 1.0), hp              # more stage-1 Isp, more energy, higher periapsis
    # the grid point at the nominal Isp is the nominal vehicle: the same flight as run 0
    at_nominal = grid[grid["stage1.isp_vac_s"] == 280.0].iloc[0]
    assert at_nominal["periapsis_alt_km"] == df.loc[0, "periapsis_alt_km"]
    summary = json.loads((tmp_path / "summary.json").read_text())["sweep"]
    assert summary["best"]["point"] == {"stage1.isp_vac_s": 290.0} and summary["best"]["run_id"] == 5
    assert summary["meeting_requirement_count"] == int((hp >= 300.0).sum())
    width, height = _png_size(tmp_path / "sweep_periapsis_alt_km.png")
    assert width >= 800 and height >= 500


# --- a 2-D sweep through the command line ------------------------------------------------------------

def test_2d_sweep_table_contour_maps_and_summary(grid_2d):
    rc, stdout, out = grid_2d
    assert rc == 0
    df = pd.read_parquet(out / "runs.parquet")
    assert len(df) == 3 * 2 + 1 and df["run_id"].tolist() == list(range(7))
    assert list(df.columns[5:7]) == ["stage3.inert_mass_kg", "stage1.isp_vac_s"]
    assert df.loc[1:, "stage3.inert_mass_kg"].tolist() == [2.5, 2.5, 3.5, 3.5, 4.5, 4.5]
    assert_frame_equal(pd.read_csv(out / "runs.csv", keep_default_na=False, na_values=[""])[["run_id"]],
                       df[["run_id"]])
    light = df[df["stage3.inert_mass_kg"] == 2.5]
    heavy = df[df["stage3.inert_mass_kg"] >= 3.5]
    assert (light["status"] == "orbit").all() and (heavy["status"] != "orbit").all()
    # --requirement-min replaces the default 300 km
    want = (df["status"] == "orbit") & (df["periapsis_alt_km"] >= 700.0)
    assert df["success"].tolist() == want.tolist()
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["sampling"] == "grid" and manifest["inputs"] == ["stage3.inert_mass_kg", "stage1.isp_vac_s"]
    assert manifest["n"] == 7 and manifest["dof"] == 6 and manifest["state"] == "complete"
    assert {"sweep_periapsis_alt_km.png", "sweep_apoapsis_alt_km.png"} <= set(manifest["files"])
    cols = {c["name"]: c for c in manifest["columns"]["runs"]}
    assert cols["stage3.inert_mass_kg"]["unit"] == "kg" and "grid axis 1 of 2" in cols["stage3.inert_mass_kg"]["description"]
    for name in ("sweep_periapsis_alt_km.png", "sweep_apoapsis_alt_km.png"):
        width, height = _png_size(out / name)
        assert width >= 800 and height >= 600, name
    s = json.loads((out / "summary.json").read_text())["sweep"]
    assert s["shape"] == [3, 2] and s["points_count"] == 6
    assert s["meeting_requirement_count"] == int(want[df.run_id > 0].sum())
    assert s["status_counts"]["orbit"] == int((df.loc[1:, "status"] == "orbit").sum())
    best = df.loc[1:][want[1:]].sort_values("periapsis_alt_km").iloc[-1]
    assert s["best"]["run_id"] == int(best["run_id"])
    assert "met by" in stdout and f"run {int(best['run_id'])}" in stdout and "sweep_periapsis_alt_km.png" in stdout


def test_figures_of_an_earlier_sweep_go_with_its_tables(tmp_path, capsys):
    out = tmp_path / "sw"
    params = ["stage3.inert_mass_kg=2.5:4.5:3"]
    assert cli.main(_sweep_args(out, params, "--plot", "periapsis_alt_km")) == 0
    assert (out / "sweep_periapsis_alt_km.png").exists()
    assert cli.main(_sweep_args(out, params, "--plot", "final_mass_kg")) == 0
    assert (out / "sweep_final_mass_kg.png").exists()
    assert not (out / "sweep_periapsis_alt_km.png").exists()          # not left beside the new tables
    assert not list(out.glob(".staging-*")) and not list(out.glob(".old-*"))
    summary = json.loads((out / "summary.json").read_text())["sweep"]
    assert summary["figures"] == ["sweep_final_mass_kg.png"]
    assert "points by status: orbit 1, suborbital 2" in capsys.readouterr().out


# --- resume ------------------------------------------------------------------------------------

STOP_AT = (4.5, 290.0)
"""The grid point (stage-3 inert mass, stage-1 Isp) at which :func:`interrupted_flight` stops."""


def interrupted_flight(vehicle, history_dt=None, wall_budget_s=None, dof=6):
    """The real flight, except that the last grid point is an interruption (Ctrl-C)."""
    from bellerophon.flight.simulate import run_flight
    if (vehicle.get("stage3.inert_mass_kg"), vehicle.get("stage1.isp_vac_s")) == STOP_AT:
        raise KeyboardInterrupt
    return run_flight(vehicle, history_dt=history_dt, wall_budget_s=wall_budget_s, dof=dof)


def test_resume_after_an_interruption_flies_only_the_missing_points(grid_2d, tmp_path, capsys):
    out = tmp_path / "sw"
    c = sweep_campaign(None, GRID_2D, requirement_min=["periapsis_alt_km=700"])
    with pytest.raises(KeyboardInterrupt):
        run_sweep(c, ["periapsis_alt_km"], jobs_count=1, out_dir=out, progress=False, chunk_runs_count=2,
                  flight=interrupted_flight)
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["state"] == "interrupted" and manifest["runs_finished"] == 6
    assert not (out / "runs.parquet").exists() and not list(out.glob("sweep_*.png"))
    rc = cli.main(_sweep_args(out, GRID_2D, "--resume", "--requirement-min", "periapsis_alt_km=700"))
    assert rc == 0, capsys.readouterr().err
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["state"] == "complete" and manifest["runs_flown_now"] == 1
    assert_frame_equal(pd.read_parquet(out / "runs.parquet"), pd.read_parquet(grid_2d[2] / "runs.parquet"))
    assert (out / "runs.csv").read_text() == (grid_2d[2] / "runs.csv").read_text()
    assert (out / "sweep_periapsis_alt_km.png").exists()
    capsys.readouterr()
    # another grid is another campaign: not resumed into this directory
    rc = cli.main(_sweep_args(out, ["stage3.inert_mass_kg=2.5:4.5:4", GRID_2D[1]], "--resume",
                              "--requirement-min", "periapsis_alt_km=700"))
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "campaign.sha256" in err[0] and "--resume" in err[0], err


# --- bad flags -------------------------------------------------------------------------------------

BAD_FLAGS = {
    "bad_path": (["--param", "stage1.isp_vacc_s=270:290:3"], "--param stage1.isp_vacc_s: a scalar numeric key",
                 "did you mean 'stage1.isp_vac_s'"),
    "out_of_range": (["--param", "stage1.isp_vac_s=40:290:3"], "--param stage1.isp_vac_s: values in [50, 500] s",
                     "START is 40"),
    "out_of_range_stop": (["--param", "stage3.inert_mass_kg=2:-1:3"], "--param stage3.inert_mass_kg: values in "
                          "(0, 1e7] kg", "STOP is -1"),
    "one_point": (["--param", "stage1.isp_vac_s=270:290:1"], "--param stage1.isp_vac_s: N >= 2", "got '1'"),
    "three_axes": (["--param", "stage1.isp_vac_s=270:290:2", "--param", "stage2.isp_vac_s=280:300:2",
                    "--param", "stage3.isp_vac_s=280:300:2"], "--param: at most 2 axes", "got 3"),
    "bad_syntax": (["--param", "stage1.isp_vac_s=270-290"], "--param: PATH=START:STOP:N", "'stage1.isp_vac_s=270-290'"),
    "bad_number": (["--param", "stage1.isp_vac_s=270:abc:3"], "--param stage1.isp_vac_s:", "STOP a finite number"),
    "no_axis": ([], "--param: at least one axis", "PATH=START:STOP:N"),
    "too_many_points": (["--param", "stage1.isp_vac_s=270:290:1001", "--param", "stage2.isp_vac_s=280:300:1000"],
                        f"--param: at most {MAX_POINTS:,} grid points", "1001 x 1000"),
    "same_path_twice": (["--param", "stage1.isp_vac_s=270:290:2", "--param", "stage1.isp_vac_s=280:300:2"],
                        "--param stage1.isp_vac_s: each path on one axis only", "given twice"),
    "one_value_axis": (["--param", "stage1.isp_vac_s=280:280:3"], "--param stage1.isp_vac_s: STOP different", ""),
    "integer_key": (["--param", "simulation.steps_per_tick_count=1:4:3"], "--param simulation.steps_per_tick_count: "
                    "whole-number points", "gives 2.5"),
    "set_on_swept_key": (["--param", "stage1.isp_vac_s=270:290:2", "--set", "stage1.isp_vac_s=280"],
                         "--set stage1.isp_vac_s: a key that no --param sweeps", ""),
    "bad_plot": (["--param", "stage1.isp_vac_s=270:290:2", "--plot", "perigee_km"], "--plot: a summary column",
                 "'perigee_km'"),
    "bad_requirement": (["--param", "stage1.isp_vac_s=270:290:2", "--requirement-min", "periapsis_alt_km"],
                        "--requirement-min: COLUMN=VALUE", ""),
    "bad_requirement_column": (["--param", "stage1.isp_vac_s=270:290:2", "--requirement-max", "tvc_time_s=5"],
                               "--requirement-max: a summary column", "'tvc_time_s'"),
    "bad_dof": (["--param", "stage1.isp_vac_s=270:290:2", "--dof", "4"], "--dof: 3 (point mass) or 6", "'4'"),
}


@pytest.mark.parametrize("name", sorted(BAD_FLAGS))
def test_bad_flags_are_one_line_exit_2_and_nothing_runs(tmp_path, capsys, name):
    flags, key, detail = BAD_FLAGS[name]
    out = tmp_path / "out"
    rc = cli.main(["sweep", *flags, "--out", str(out)])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert rc == 2
    assert len(lines) == 1, captured.err
    assert lines[0].startswith("bellerophon: error: <command line>: " + key), lines[0]
    assert detail in lines[0]
    assert "Traceback" not in captured.err and captured.out == ""
    assert not out.exists()                   # nothing ran, nothing was written


def test_the_range_of_a_swept_key_is_its_loader_range():
    from bellerophon.vehicle.launcher_schema import key_spec
    for path in ("stage1.isp_vac_s", "environment.density_scale", "stage2.tvc.limit_deg"):
        spec = key_spec(path)
        lo = spec.lo if not spec.lo_open else float(np.nextafter(spec.lo, np.inf))
        sweep_campaign(None, [f"{path}={lo!r}:{spec.hi!r}:2"])            # the closed range itself is accepted
        with pytest.raises(InputError, match="physical range"):
            sweep_campaign(None, [f"{path}={lo!r}:{spec.hi * 1.001 + 1e-9!r}:2"])


# --- dof -------------------------------------------------------------------------------------------

def flight_without_dof(vehicle, history_dt=None, wall_budget_s=None):
    from bellerophon.flight.simulate import run_flight
    return run_flight(vehicle, history_dt=history_dt, wall_budget_s=wall_budget_s)


def test_dof_is_recorded_threaded_and_checked_on_resume(grid_2d, tmp_path, capsys):
    out = tmp_path / "sw3"
    params = ["stage1.isp_vac_s=270:290:2"]
    assert cli.main(_sweep_args(out, params, "--dof", "3")) == 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["dof"] == 3
    assert json.loads((out / "summary.json").read_text())["dof"] == 3
    assert "3DOF" in capsys.readouterr().out
    p3 = pd.read_parquet(out / "runs.parquet").set_index("run_id")
    p6 = pd.read_parquet(grid_2d[2] / "runs.parquet").set_index("run_id")
    assert p3.loc[0, "status"] == "orbit"
    # the point mass flies another trajectory (a few km lower), not the 6DOF's
    assert 0.5 < abs(p3.loc[0, "periapsis_alt_km"] - p6.loc[0, "periapsis_alt_km"]) < 30.0
    assert (p3["tvc_saturated_time_s"] == 0.0).all() and (p3["max_tvc_delta_deg"] == 0.0).all()
    # a resume with another dof is refused, naming the key
    rc = cli.main(_sweep_args(out, params, "--resume", "--dof", "6"))
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and ": dof: " in err[0] and "was 3, now 6" in err[0]
    # montecarlo takes --dof too, and flies the same nominal in 3DOF as the sweep
    mc = tmp_path / "mc"
    small = Path(__file__).resolve().parents[1] / "data" / "small.toml"
    assert cli.main(["montecarlo", "--campaign", str(small), "-n", "2", "--runs", "0", "--jobs", "1", "--out", str(mc),
                     "--dof", "3"]) == 0
    assert json.loads((mc / "manifest.json").read_text())["dof"] == 3
    assert pd.read_parquet(mc / "runs.parquet").loc[0, "periapsis_alt_km"] == p3.loc[0, "periapsis_alt_km"]
    # a flight function without the point-mass mode flies 6DOF only
    c = sweep_campaign(None, params)
    with pytest.raises(InputError, match="--dof: 6 with this flight function"):
        run_sweep(c, ["periapsis_alt_km"], options=RunOptions(dof=3, flight=flight_without_dof, jobs_count=1, progress=False))
    with pytest.raises(InputError, match="--dof: 3 .point mass. or 6"):
        RunOptions(dof=5)


# --- figures of degenerate grids -----------------------------------------------------------------

def _synthetic_grid(status, periapsis_km):
    """A 3 x 2 sweep table (keys a_kg, b_s) with one status and periapsis for every grid point."""
    from bellerophon.results.requirement import Requirement
    req = Requirement(minimum={"periapsis_alt_km": 300.0})
    rows = [{"run_id": 0, "status": "orbit", "a_kg": 2.0, "b_s": 15.0, "periapsis_alt_km": 500.0}]
    rows += [{"run_id": 1 + 2 * i + j, "status": status, "a_kg": x, "b_s": y, "periapsis_alt_km": periapsis_km}
             for i, x in enumerate((1.0, 2.0, 3.0)) for j, y in enumerate((10.0, 20.0))]
    table = pd.DataFrame(rows)
    table["success"] = req.evaluate(table)[0]
    return table, req


@pytest.mark.parametrize("status,periapsis_km,title,legend", [
    ("impact", -5000.0, "0/6 grid points", ["met at no grid point", "no orbit (impact 6)"]),
    ("orbit", 400.0, "6/6 grid points", ["met at every grid point", "meets the requirement (6)"])])
def test_contour_map_of_a_grid_where_nothing_flies_or_nothing_varies(tmp_path, status, periapsis_km, title, legend):
    from bellerophon.figures.common import save
    from bellerophon.figures.sweep import sweep_contour_figure
    table, req = _synthetic_grid(status, periapsis_km)
    fig = sweep_contour_figure(table, [("a_kg", [1.0, 2.0, 3.0]), ("b_s", [10.0, 20.0])],
                               "periapsis_alt_km", req)
    assert title in fig.axes[0].get_title()
    texts = " / ".join(t.get_text() for t in fig.legends[0].get_texts())
    assert all(words in texts for words in legend), texts
    assert "run 0 (nominal)" in texts
    width, _ = _png_size(save(fig, tmp_path / "map.png"))
    assert width >= 800
