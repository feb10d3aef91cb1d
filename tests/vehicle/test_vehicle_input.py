"""Bad vehicle input: one line naming the file, the key and the expected form; exit 2; no traceback."""
import math
import os
import shutil
import subprocess
import sys
import tomllib

import pytest

from bellerophon.cli import main
from bellerophon.errors import InputError
from bellerophon.flight.simulate import run_flight
from bellerophon.units import unit_of
from bellerophon.vehicle import DEFAULT_VEHICLE_DIR, load_vehicle, parse_override
from bellerophon.vehicle.launcher_schema import key_spec
from bellerophon.vehicle.schema import Num


@pytest.fixture
def vehicle_dir(tmp_path):
    d = tmp_path / "veh"
    shutil.copytree(DEFAULT_VEHICLE_DIR, d)
    return d


def _edit(path, old, new):
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))


CASES = [
    ("missing key", "vehicle.toml", "isp_vac_s = 280.0\n", "", "stage1.isp_vac_s", "required key"),
    ("no unit suffix", "vehicle.toml", "isp_vac_s = 280.0", "isp_vac = 280.0", "stage1.isp_vac", "unit suffix"),
    ("negative mass", "vehicle.toml", "propellant_mass_kg = 141.0", "propellant_mass_kg = -141.0",
     "stage1.propellant_mass_kg", "expected a number in (0, 1e7] kg, got -141.0"),
    ("zero mass", "vehicle.toml", "inert_mass_kg = 5.3", "inert_mass_kg = 0.0", "stage2.inert_mass_kg",
     "expected a number in (0, 1e7] kg, got 0.0"),
    ("huge Isp", "vehicle.toml", "isp_vac_s = 280.0", "isp_vac_s = 1e308", "stage1.isp_vac_s",
     "expected a number in [50, 500] s, got 1e+308"),
    ("infinite time", "vehicle.toml", "max_flight_time_s = 3000.0", "max_flight_time_s = inf",
     "simulation.max_flight_time_s", "expected a number in [1, 1e6] s, got inf"),
    ("fractional count", "vehicle.toml", "steps_per_tick_count = 1 ", "steps_per_tick_count = 1.5 ",
     "simulation.steps_per_tick_count", "expected an integer in [1, 100], got 1.5"),
    ("bad inertia", "vehicle.toml", "[1.130, 46.48, 46.48]", "[1.130, 46.48, -46.48]",
     "stage1.mass_properties.inertia_empty_kg_m2", "expected a list of three numbers in (0, 1e11] kg_m2"),
    ("no stage for the fairing", "vehicle.toml", "jettison_stage_count = 1 ", "jettison_stage_count = 4 ",
     "fairing.jettison_stage_count", "expected an integer in [1, 3] (a stage number), got 4"),
    ("non-monotonic table", "aero.csv", "1.1,0.60", "0.95,0.60", "mach", "strictly increasing"),
    ("unknown model", "vehicle.toml", 'atmosphere_model = "ussa1976"', 'atmosphere_model = "msis"',
     "environment.atmosphere_model", "one of 'coesa_matlab' | 'ussa1976'"),
    ("malformed TOML", "vehicle.toml", "[stage1.tvc]", "[stage1.tvc", "TOML syntax", "valid TOML"),
    ("unknown key", "vehicle.toml", "limit_deg = 10.0", "limt_deg = 10.0", "stage1.tvc.limt_deg", "unknown key"),
    ("missing table file", "vehicle.toml", 'wind_table = "wind.csv"', 'wind_table = "gusts.csv"',
     "environment.wind_table", "existing CSV file"),
]


@pytest.mark.parametrize("name, file, old, new, key, expected", CASES, ids=[c[0] for c in CASES])
def test_bad_vehicle_is_one_line_with_file_key_and_expectation(vehicle_dir, tmp_path, capsys, name, file, old,
                                                               new, key, expected):
    _edit(vehicle_dir / file, old, new)
    code = main(["nominal", str(vehicle_dir), "--no-plot", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert len(err.splitlines()) == 1, err
    assert file in err and key in err and expected in err, err
    assert not (tmp_path / "out").exists()


def test_bad_input_from_a_real_process_has_no_traceback(vehicle_dir, tmp_path):
    _edit(vehicle_dir / "vehicle.toml", "propellant_mass_kg = 141.0", "propellant_mass_kg = -1.0")
    proc = subprocess.run([sys.executable, "-m", "bellerophon", "nominal", str(vehicle_dir), "--no-plot",
                           "--out", str(tmp_path / "o")], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert proc.stderr.strip().count("\n") == 0
    assert "vehicle.toml: stage1.propellant_mass_kg: expected a number in (0, 1e7] kg, got -1.0" in proc.stderr


def test_set_override_errors_name_the_key(capsys, tmp_path):
    code = main(["nominal", "--set", "stage1.isp_vacuum_s=300", "--no-plot", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert code == 2 and "--set: stage1.isp_vacuum_s" in err


def test_overrides_are_parsed_as_toml_values_and_leave_the_original_untouched():
    v = load_vehicle()
    assert parse_override("stage1.isp_vac_s=285") == ("stage1.isp_vac_s", 285)
    assert parse_override('environment.atmosphere_model = coesa_matlab') == ("environment.atmosphere_model",
                                                                               "coesa_matlab")
    v2 = v.with_overrides(dict([parse_override("stage1.isp_vac_s=285.5")]))
    assert v2.get("stage1.isp_vac_s") == 285.5 and v.get("stage1.isp_vac_s") == 280.0
    assert "stage3.tvc.bias_y_deg" in v.numeric_paths()
    assert "stage1.mass_properties.inertia_full_kg_m2" not in v.numeric_paths()   # lists are not dispersible


def test_load_vehicle_applies_set_strings_or_a_mapping_like_with_overrides():
    by_hand = load_vehicle().with_overrides({"stage1.isp_vac_s": 285, "stage2.tvc.limit_deg": 4.5}, origin="--set")
    strings = load_vehicle(None, ["stage1.isp_vac_s=285", "stage2.tvc.limit_deg = 4.5"])
    mapping = load_vehicle(DEFAULT_VEHICLE_DIR, {"stage1.isp_vac_s": 285, "stage2.tvc.limit_deg": 4.5})
    assert strings.data == by_hand.data == mapping.data and strings.n_stages == 3
    assert load_vehicle(overrides=()).data == load_vehicle().data
    with pytest.raises(InputError, match=r"^--set: stage1\.isp_vac_s: expected a number in \[50, 500\] s, got 1000$"):
        load_vehicle(overrides=["stage1.isp_vac_s=1000"])
    with pytest.raises(InputError, match=r"^overrides: stage1\.isp_vac_s: expected a number in \[50, 500\] s"):
        load_vehicle(overrides={"stage1.isp_vac_s": 1000})


@pytest.mark.parametrize("text, example", [
    ("stage1.isp_vac_s", "--set stage1.isp_vac_s=VALUE"),        # `--set stage1.isp_vac_s 285`: 285 is another argument
    ("stage1.isp_vac_s 285", "--set stage1.isp_vac_s=285"),      # `--set "stage1.isp_vac_s 285"`
    ("stage1.isp_vac_s=", "--set stage1.isp_vac_s=VALUE"),
    ("=285", "--set stage1.isp_vac_s=285"),
])
def test_a_set_without_key_equals_value_says_what_set_expects(tmp_path, text, example):
    # read before the vehicle: with a space the value lands on VEHICLE_DIR, which does not exist
    with pytest.raises(InputError) as e:
        load_vehicle(tmp_path / "285", [text])
    line = str(e.value)
    assert line.startswith(f"--set: {text}: expected KEY=VALUE in one argument, e.g. {example}; got "), line
    assert "\n" not in line
    with pytest.raises(InputError) as e:
        parse_override(text)
    assert str(e.value) == line


@pytest.mark.parametrize("key, near", [
    ("stage1.isp_vac", "did you mean 'stage1.isp_vac_s'?"),
    ("stage1.isp_vacuum_s", "did you mean 'stage1.isp_vac_s'?"),
    ("isp_vac", "did you mean 'stage1.isp_vac_s', 'stage2.isp_vac_s' or 'stage3.isp_vac_s'?"),
    ("stage1.tvc.limt_deg", "did you mean 'stage1.tvc.limit_deg'?"),
    ("stage2.thrust_tabel", "did you mean 'stage2.thrust_table'?"),   # an optional key the file leaves out
])
def test_an_unknown_set_key_suggests_the_near_match(key, near):
    with pytest.raises(InputError) as e:
        load_vehicle(overrides=[f"{key}=285"])
    assert str(e.value) == f"--set: {key}: a dotted path to an existing key of the vehicle file; {near}"


def test_an_unknown_key_far_from_every_path_gets_no_suggestion():
    with pytest.raises(InputError) as e:
        load_vehicle(overrides=["warp_drive_factor=9"])
    assert str(e.value) == "--set: warp_drive_factor: a dotted path to an existing key of the vehicle file"


def test_an_aircraft_override_suggests_its_own_optional_keys():
    with pytest.raises(InputError) as e:
        load_vehicle(ROOT / "trajectories" / "b747", ["environment.gravity_fixed=9.8"])
    assert "did you mean 'environment.gravity_fixed_m_per_s2'?" in str(e.value)
    v = load_vehicle(ROOT / "trajectories" / "b747", ["environment.gravity_fixed_m_per_s2=9.8"])
    assert v.get("environment.gravity_fixed_m_per_s2") == 9.8


# --- physical ranges --------------------------------------------------------------------------------

ROOT = DEFAULT_VEHICLE_DIR.parents[1]
STATUSES = {"orbit", "suborbital", "escape", "impact", "loss_of_control", "non_finite", "timeout"}
"""How a flight may end (bellerophon.flight.output's status column), short of an exception."""


@pytest.mark.parametrize("override, line", [
    ("stage1.isp_vac_s=1e308", "--set: stage1.isp_vac_s: expected a number in [50, 500] s, got 1e+308"),
    ("environment.density_scale=1e308", "--set: environment.density_scale: expected a number in [0, 10], got 1e+308"),
    ("simulation.max_flight_time_s=1e308",
     "--set: simulation.max_flight_time_s: expected a number in [1, 1e6] s, got 1e+308"),
    ("stage2.thrust_vac_kN=2e5", "--set: stage2.thrust_vac_kN: expected a number in (0, 1e5] kN, got 200000.0"),
    ("simulation.gnc_rate_powered_Hz=0.5",
     "--set: simulation.gnc_rate_powered_Hz: expected a number in [1, 1e4] Hz, got 0.5"),
    ("launch.lat_deg=91", "--set: launch.lat_deg: expected a number in [-90, 90] deg, got 91"),
])
def test_out_of_range_overrides_are_one_line_with_the_range_and_its_unit(capsys, tmp_path, override, line):
    # these three once raised ZeroDivisionError / OverflowError deep in the flight
    code = main(["nominal", "--set", override, "--no-plot", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and err == f"bellerophon: error: {line}\n"
    assert not (tmp_path / "out").exists()


def _numeric_paths(data, prefix=""):
    """Every dotted path of the vehicle whose value is a number or a list of numbers."""
    for key, value in data.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            yield from _numeric_paths(value, path)
        elif isinstance(value, (int, float, list)) and not isinstance(value, bool):
            yield path


def _ends(spec):
    """(accepted, refused) values at both ends of a range."""
    step = 1 if spec.integer else None
    below = spec.lo - (step or 1e-6 * max(1.0, abs(spec.lo)))
    above = spec.hi + (step or 1e-6 * max(1.0, abs(spec.hi)))
    accepted = [spec.hi] + ([] if spec.lo_open else [spec.lo])
    refused = [below, above] + ([spec.lo] if spec.lo_open else [])
    return accepted, refused


def _value(spec, x):
    x = int(x) if spec.integer else float(x)
    return [x] * 3 if spec.size == 3 else x


def test_every_numeric_key_has_a_range_and_both_ends_are_checked():
    v = load_vehicle()
    paths = list(_numeric_paths(v.data))
    assert len(paths) > 100 and "stage3.tvc.bias_y_deg" in paths and "stage1.mass_properties.inertia_full_kg_m2" in paths
    for path in paths:
        spec = key_spec(path)
        assert isinstance(spec, Num), f"{path} has no physical range"
        assert spec.accepts(v.get(path)), path                       # the shipped value is inside
        unit = unit_of(path.rsplit(".", 1)[-1])
        accepted, refused = _ends(spec)
        for x in accepted:
            if path == "fairing.jettison_stage_count" and x > v.n_stages:
                continue                                            # also bounded by the stage count
            assert v.with_overrides({path: _value(spec, x)}).get(path) == _value(spec, x), path
        bad = [_value(spec, x) for x in refused] + [[x] * 3 if spec.size == 3 else x
                                                    for x in (math.inf, -math.inf, math.nan, "1.0", True)]
        for x in bad:
            with pytest.raises(InputError) as e:
                v.with_overrides({path: x}, origin="--set")
            assert str(e.value).startswith(f"--set: {path}: expected {spec.expected(unit)}, got "), str(e.value)
            assert unit == "" or str(e.value).split(", got")[0].endswith(f"] {unit}"), str(e.value)


def _extremes(dispersion, nominal):
    """The two most extreme values a shipped dispersion can fly (its truncation or bounds)."""
    mode, dist = dispersion.get("mode", "add"), dispersion["dist"]
    if dist == "normal":
        assert "clip_sigma" in dispersion, "an untruncated normal has no extreme"
        half = dispersion["sigma"] * dispersion["clip_sigma"]
        ds = (-half, half)
    elif dist == "uniform":
        ds = ((-dispersion["half_width"], dispersion["half_width"]) if "half_width" in dispersion
              else (dispersion["low"], dispersion["high"]))
    else:
        ds = (min(dispersion["values"]), max(dispersion["values"]))
    return [nominal + d if mode == "add" else nominal * (1 + d) if mode == "scale" else d for d in ds]


@pytest.mark.parametrize("campaign", ["default.toml", "purdue.toml"])
def test_every_value_the_shipped_campaigns_can_fly_is_inside_the_ranges(campaign):
    text = tomllib.loads((ROOT / "campaigns" / campaign).read_text())
    v = load_vehicle()
    low, high = {}, {}
    for d in text["dispersion"]:
        lo, hi = _extremes(d, v.get(d["path"]))
        low[d["path"]], high[d["path"]] = lo, hi
        for x in (lo, hi):
            v.with_overrides({d["path"]: x})                        # no InputError
    v.with_overrides(low)
    v.with_overrides(high)


def test_every_range_end_flies_to_a_status_without_an_exception():
    """Each numeric key alone at either end of its range: the flight ends with a status (no
    ZeroDivisionError or OverflowError as 1e308 once gave)."""
    v = load_vehicle()
    statuses = set()
    for path in _numeric_paths(v.data):
        spec = key_spec(path)
        accepted, _ = _ends(spec)
        if spec.lo_open:
            accepted.append(spec.lo + (1 if spec.integer else 1e-6 * max(1.0, spec.hi)))
        for x in accepted:
            if path == "fairing.jettison_stage_count" and x > v.n_stages:
                continue
            overrides = {path: _value(spec, x)}
            if path in ("simulation.gnc_rate_powered_Hz", "simulation.gnc_rate_coast_Hz",
                        "simulation.steps_per_tick_count"):
                overrides["simulation.max_flight_time_s"] = 20.0    # up to 1e6 RK4 steps a second
            elif path != "simulation.max_flight_time_s":
                overrides["simulation.max_flight_time_s"] = 200.0   # through stage-2 burnout
            s = run_flight(v.with_overrides(overrides)).summary
            statuses.add(s["status"])
    assert statuses <= STATUSES, statuses


# --- CSV tables -----------------------------------------------------------------------------------

TABLE_CASES = [
    ("negative Mach", "aero.csv", "0.0,0.32,0.12,2.00,0.18", "-0.5,0.32,0.12,2.00,0.18", "mach",
     "expected finite numbers in [0, 100] in every row, got -0.5 in row 1"),
    ("negative CA", "aero.csv", "0.6,0.30,", "0.6,-0.30,", "ca_power_off_coeff", "got -0.3 in row 2"),
    ("base drag above CA", "aero.csv", "0.6,0.30,0.12", "0.6,0.30,0.42", "ca_base_coeff",
     "at most ca_power_off_coeff"),
    ("CP outside the body", "aero.csv", "2.00,0.18\n0.6", "2.00,1.80\n0.6", "cp_ratio",
     "expected finite numbers in [0, 1] in every row, got 1.8 in row 1"),
    ("text in a cell", "aero.csv", "0.6,0.30,0.12,2.05", "0.6,0.30,0.12,abc", "cn_alpha_per_rad", "got 'abc' in row 2"),
    ("empty cell", "steering.csv", "5.0,90.0,90.0", "5.0,,90.0", "pitch_deg", "got nan in row 2"),
    ("pitch beyond the zenith", "steering.csv", "5.0,90.0,90.0", "5.0,95.0,90.0", "pitch_deg",
     "expected finite numbers in [-90, 90] deg in every row, got 95.0 in row 2"),
    ("negative time", "steering.csv", "0.0,90.0,90.0", "-1.0,90.0,90.0", "t_s", "[0, 1e6] s"),
    ("hurricane", "wind.csv", "0.0,0.0,0.0", "0.0,0.0,900.0", "wind_east_m_per_s", "[-200, 200] m_per_s"),
    ("infinite wind", "wind.csv", "0.0,0.0,0.0", "0.0,inf,0.0", "wind_north_m_per_s", "got inf in row 1"),
]


@pytest.mark.parametrize("name, file, old, new, key, expected", TABLE_CASES, ids=[c[0] for c in TABLE_CASES])
def test_bad_table_values_are_one_line_naming_the_file_and_column(vehicle_dir, tmp_path, capsys, name, file, old,
                                                                    new, key, expected):
    _edit(vehicle_dir / file, old, new)
    code = main(["nominal", str(vehicle_dir), "--no-plot", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"{vehicle_dir / file}: {key}: " in err and expected in err, err


def _thrust_table(vehicle_dir, rows):
    (vehicle_dir / "thrust1.csv").write_text("t_s,thrust_vac_kN\n" + "".join(f"{t},{f}\n" for t, f in rows))
    _edit(vehicle_dir / "vehicle.toml", "thrust_vac_kN = 6.3 ", 'thrust_table = "thrust1.csv"')


@pytest.mark.parametrize("rows, expected", [
    ([(0.0, -6.3), (60.0, -6.3)], "thrust_vac_kN: expected finite numbers in [0, 1e5] kN in every row, got -6.3 in row 1"),
    ([(0.0, 6.3), (30.0, -1.0), (60.0, 6.3)], "got -1.0 in row 2"),
    ([(0.0, 0.0), (60.0, 0.0)], "thrust_vac_kN: some positive thrust (the integral of thrust_vac_kN over t_s is 0"),
], ids=["negative", "negative dip", "all zero"])
def test_thrust_tables_without_positive_thrust_are_refused(vehicle_dir, tmp_path, capsys, rows, expected):
    # a -6.3 kN table once reached orbit, and an all-zero one flew to non_finite
    _thrust_table(vehicle_dir, rows)
    code = main(["nominal", str(vehicle_dir), "--no-plot", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1, err
    assert f"{vehicle_dir / 'thrust1.csv'}: thrust_vac_kN: " in err and expected in err, err


def test_a_table_with_one_burning_row_is_accepted(vehicle_dir):
    _thrust_table(vehicle_dir, [(0.0, 0.0), (1.0, 6.3), (60.0, 0.0)])
    assert load_vehicle(vehicle_dir).table("stage1.thrust_table")["thrust_vac_kN"].tolist() == [0.0, 6.3, 0.0]


def _cli(args, timeout=60):
    return subprocess.run([sys.executable, "-m", "bellerophon"] + args, capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("kind", ["fifo", "directory", "dev_zero"])
def test_a_table_that_is_not_a_regular_file_is_refused_before_it_is_opened(vehicle_dir, tmp_path, kind):
    wind = vehicle_dir / "wind.csv"
    wind.unlink()
    if kind == "fifo":
        os.mkfifo(wind)                 # opening it for reading would block forever
    elif kind == "directory":
        wind.mkdir()
    else:
        wind.symlink_to("/dev/zero")    # reading it would never end
    proc = _cli(["nominal", str(vehicle_dir), "--no-plot", "--out", str(tmp_path / "out")], timeout=60)
    what = {"fifo": "a FIFO", "directory": "a directory", "dev_zero": "a device"}[kind]
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert f"vehicle.toml: environment.wind_table: a regular CSV file ({wind} is {what})" in proc.stderr


def test_a_vehicle_file_that_is_a_fifo_is_refused(tmp_path):
    d = tmp_path / "veh"
    d.mkdir()
    os.mkfifo(d / "vehicle.toml")
    proc = _cli(["nominal", str(d), "--no-plot", "--out", str(tmp_path / "out")], timeout=60)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1, proc.stderr
    assert f"{d / 'vehicle.toml'}: (file): a regular vehicle file ({d / 'vehicle.toml'} is a FIFO)" in proc.stderr


def test_a_csv_parse_error_is_one_line(vehicle_dir, tmp_path):
    _edit(vehicle_dir / "aero.csv", "0.6,0.30,0.12,2.05,0.18", "0.6,0.30,0.12,2.05,0.18,7,8")
    proc = _cli(["nominal", str(vehicle_dir), "--no-plot", "--out", str(tmp_path / "out")])
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr             # pandas' message has a line break
    assert f"{vehicle_dir / 'aero.csv'}: aero_table: a readable CSV table (Error tokenizing data." in proc.stderr


def test_model_names_are_spelled_only_in_core_model_ids():
    """The vehicle schemas take every selectable model's name from bellerophon/core/model_ids.py:
    no string literal of bellerophon/vehicle/ (docstrings and f-string parts aside) is one ("none" is also a value of
    simulation.mdot_momentum_term_mode, a switch and not a model)."""
    import ast
    from pathlib import Path

    from bellerophon.core import model_ids
    names = {n for models in (model_ids.ATMOSPHERE_MODELS, model_ids.GRAVITY_MODELS, model_ids.AERO_MODELS,
                              model_ids.ENGINE_MODELS) for n in models} - {"none"}
    found = []
    for path in sorted((Path(model_ids.__file__).parents[1] / "vehicle").glob("*.py")):
        tree = ast.parse(path.read_text())
        skipped = {id(node.body[0].value) for node in ast.walk(tree)            # docstrings
                   if isinstance(node, (ast.Module, ast.FunctionDef, ast.ClassDef)) and node.body
                   and isinstance(node.body[0], ast.Expr) and isinstance(node.body[0].value, ast.Constant)}
        skipped |= {id(part) for node in ast.walk(tree) if isinstance(node, ast.JoinedStr) for part in node.values}
        found += [f"{path.name}:{node.lineno}: {node.value!r}" for node in ast.walk(tree)
                  if isinstance(node, ast.Constant) and node.value in names and id(node) not in skipped]
    assert found == []
    from bellerophon.vehicle.aircraft_schema import AIRCRAFT_SECTIONS
    from bellerophon.vehicle.launcher_schema import SECTIONS
    assert [g for g in model_ids.GRAVITY_MODELS if SECTIONS["environment"]["gravity_model"][0](g)] == ["none", "point", "j2"]
    assert all(AIRCRAFT_SECTIONS["environment"]["gravity_model"][0](g) for g in model_ids.GRAVITY_MODELS)
