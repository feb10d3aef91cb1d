"""Vehicle files: ``vehicle.toml`` plus CSV tables, loaded, validated and overridden by path.

A :class:`Vehicle` keeps the values exactly as written in the file (file units, unit-suffixed
keys), so that a dotted path such as ``stage1.isp_vac_s`` means the same thing in the vehicle
file, in ``--set`` overrides and in campaign dispersions. Conversion to SI happens once, in
:mod:`bellerophon.params`. Every problem is reported as an :class:`~bellerophon.errors.InputError`
naming the file, the key and the expected form, on one line.

Every numeric key has a physical range (:class:`Num`), in the unit of its suffix, stated once in
the schema tables below (:data:`SECTIONS`, :data:`STAGE_KEYS`, :data:`STAGE_SUBSECTIONS`); so
has every column of the CSV tables (:data:`TABLE_COLUMNS`). The same checks apply to ``--set``
overrides and to campaign dispersions (:meth:`Vehicle.with_overrides`). A value outside its range
reads ``vehicle.toml: stage1.isp_vac_s: expected a number in [50, 500] s, got 1e+308``. A file
that is not a regular file (a FIFO, a directory, ``/dev/zero``) is refused before it is opened.
"""
import os
import stat
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bellerophon.core.model_ids import ATMOSPHERE_MODELS
from bellerophon.errors import InputError
from bellerophon.units import unit_of

from .aircraft_schema import (AIRCRAFT_OPTIONAL, AIRCRAFT_OPTIONAL_SECTIONS, AIRCRAFT_SECTIONS, DERIVATIVES_SECTION,
                              PILOT_TABLE, cross_checks)
from .schema import (ANGLE, ATTITUDE_ERROR, BODY_RATE, DAMPING, DRAG_AREA, DRAG_COEFF, DURATION, GAIN, GUIDANCE_AIMS,
                     GUIDANCE_LAWS, INTEGRAL_GAIN, KINDS, LATERAL, MASS, MASS_OR_NONE, MISALIGNMENT, RATE, REACHING,
                     SCALE, STATION, WIND, Num, is_number, choice)

DEFAULT_VEHICLE_DIR = Path(__file__).resolve().parents[2] / "trajectories" / "b1"

# --- the schema of vehicle.toml: section -> key -> kind (a Num is a numeric key and its range) --
SECTIONS = {
    "": {"name": "str", "description": "str", "kind": choice("launcher", "aircraft")},
    "launch": {
        "lat_deg": Num(-90.0, 90.0), "lon_deg": ANGLE, "alt_m": Num(-1000.0, 1e6), "azimuth_deg": ANGLE,
        "pitch_deg": Num(-90.0, 90.0), "roll_deg": ANGLE, "attitude_error_roll_deg": ATTITUDE_ERROR,
        "attitude_error_pitch_deg": ATTITUDE_ERROR, "attitude_error_yaw_deg": ATTITUDE_ERROR,
        "rate_roll_deg_per_s": BODY_RATE, "rate_pitch_deg_per_s": BODY_RATE, "rate_yaw_deg_per_s": BODY_RATE,
        "greenwich_angle_deg": ANGLE,
    },
    "environment": {
        "atmosphere_model": choice(*ATMOSPHERE_MODELS), "gravity_model": choice("point", "j2", "none"),
        "density_scale": SCALE, "wind_table": "table", "wind_north_offset_m_per_s": WIND,
        "wind_east_offset_m_per_s": WIND, "aero_off_alt_km": Num(0.0, 1000.0, lo_open=True),
    },
    "guidance": {"steering_table": "table", "heading_reference_mode": choice("launch_plane", "local"),
                 "target_alt_km": Num(0.0, 1e5, lo_open=True), "freeze_time_s": Num(0.0, 1e4),
                 "solution_rate_Hz": RATE},
    "rcs": {"torque_max_N_m": Num(0.0, 1e6), "surface_gain_per_s": GAIN, "reaching_rad_per_s2": REACHING,
            "boundary_layer_rad_per_s": GAIN, "integral_gain_per_s2": INTEGRAL_GAIN},
    "simulation": {
        "gnc_rate_powered_Hz": RATE, "gnc_rate_coast_Hz": RATE, "gnc_rate_vacuum_coast_Hz": RATE,
        "point_mass_rate_powered_Hz": RATE, "point_mass_rate_coast_Hz": Num(0.01, 10000.0),
        "steps_per_tick_count": Num(1, 100, integer=True), "max_flight_time_s": Num(1.0, 1e6),
        "loss_of_control_deg": Num(0.0, 180.0, lo_open=True), "orbit_min_periapsis_alt_km": Num(0.0, 1e5),
        "jet_damping_mode": choice("on", "off"), "mdot_momentum_term_mode": choice("none", "mathworks"),
    },
    "fairing": {"mass_kg": MASS_OR_NONE, "jettison_stage_count": Num(1, 100, integer=True),
                "drag_area_m2": DRAG_AREA, "drag_coeff": DRAG_COEFF},
    "payload": {"mass_kg": MASS_OR_NONE},
    "margins": {"gain_margin_min_dB": Num(0.0, 100.0), "phase_margin_min_deg": Num(0.0, 180.0),
                "slice_every_s": Num(0.1, 1e4)},
}
OPTIONAL_SECTIONS = ("margins",)
"""Launcher tables a file may leave out: the TVC-loop margin requirement (bellerophon margins)."""
STAGE_KEYS = {
    "propellant_mass_kg": MASS, "inert_mass_kg": MASS, "isp_vac_s": Num(50.0, 500.0),
    "thrust_vac_kN": Num(0.0, 1e5, lo_open=True), "thrust_table": "table",
    "burn_rate_scale": Num(0.1, 10.0), "nozzle_exit_area_m2": Num(0.0, 100.0),
    "thrust_station_m": STATION, "thrust_misalignment_y_deg": MISALIGNMENT,
    "thrust_misalignment_z_deg": MISALIGNMENT, "thrust_offset_y_m": LATERAL, "thrust_offset_z_m": LATERAL,
    "ignition_mode": choice("release", "delay", "time", "apoapsis"), "ignition_delay_s": DURATION,
    "ignition_time_s": DURATION, "ignition_apoapsis_lead_ratio": Num(0.0, 10.0), "separation_delay_s": DURATION,
    "spent_drag_area_m2": DRAG_AREA, "spent_drag_coeff": DRAG_COEFF,
    "steering_mode": choice(*GUIDANCE_LAWS), "steering_aim_mode": choice(*GUIDANCE_AIMS),
}
SPENT_KEYS = ("spent_drag_area_m2", "spent_drag_coeff")
"""Required for every stage that separates (all but the last): its fall to the ground (docs/model.md §6.3)."""
STAGE_OPTIONAL = {"thrust_vac_kN", "thrust_table", "ignition_delay_s", "ignition_time_s",
                  "ignition_apoapsis_lead_ratio", "steering_mode", "steering_aim_mode", *SPENT_KEYS}
SECTION_OPTIONAL = {"guidance": ("target_alt_km", "freeze_time_s", "solution_rate_Hz"),
                    "margins": ("gain_margin_min_dB", "phase_margin_min_deg", "slice_every_s")}
"""Keys a section may leave out: the closed-loop targets, required once a stage flies closed loop."""
SUBSECTION_OPTIONAL = {"mass_properties": ("ixz_full_kg_m2", "ixz_empty_kg_m2")}
"""Stage sub-table keys that may be left out: the product of inertia (0: principal axes)."""
STAGE_SUBSECTIONS = {
    "mass_properties": {
        "cg_full_station_m": STATION, "cg_empty_station_m": STATION,
        "inertia_full_kg_m2": Num(0.0, 1e11, lo_open=True, size=3),
        "inertia_empty_kg_m2": Num(0.0, 1e11, lo_open=True, size=3),
        "inertia_scale": Num(0.0, 10.0, lo_open=True), "cg_offset_y_m": LATERAL, "cg_offset_z_m": LATERAL,
        "ixz_full_kg_m2": Num(-1e11, 1e11), "ixz_empty_kg_m2": Num(-1e11, 1e11),
        "nose_station_m": STATION, "length_m": Num(0.0, 1000.0, lo_open=True),
        "diameter_m": Num(0.0, 100.0, lo_open=True),
    },
    "aero": {"aero_table": "table", "ca_scale": SCALE, "cn_alpha_scale": SCALE, "cp_shift_m": Num(-100.0, 100.0),
             "pitch_damping_per_rad": DAMPING, "roll_damping_per_rad": DAMPING},
    "tvc": {"limit_deg": Num(0.0, 90.0, lo_open=True), "time_constant_s": Num(0.0, 10.0, lo_open=True),
            "rate_limit_deg_per_s": Num(0.0, 1e4, lo_open=True), "bias_y_deg": MISALIGNMENT,
            "bias_z_deg": MISALIGNMENT, "gain_scale": SCALE},
    "autopilot": {"surface_gain_per_s": GAIN, "reaching_rad_per_s2": REACHING,
                  "boundary_layer_rad_per_s": GAIN, "integral_gain_per_s2": INTEGRAL_GAIN},
}
# CSV tables: table key -> ({column: range in its unit}, column that must increase strictly)
TABLE_COLUMNS = {
    "aero_table": ({"mach": Num(0.0, 100.0), "ca_power_off_coeff": Num(0.0, 100.0),
                    "ca_base_coeff": Num(0.0, 100.0), "cn_alpha_per_rad": Num(0.0, 100.0),
                    "cp_ratio": Num(0.0, 1.0)}, "mach"),
    "steering_table": ({"t_s": DURATION, "pitch_deg": Num(-90.0, 90.0), "azimuth_deg": ANGLE}, "t_s"),
    "wind_table": ({"alt_m": Num(-1000.0, 1e7), "wind_north_m_per_s": WIND, "wind_east_m_per_s": WIND}, "alt_m"),
    "thrust_table": ({"t_s": DURATION, "thrust_vac_kN": Num(0.0, 1e5)}, "t_s"),
    "input_table": PILOT_TABLE,
}


def key_spec(path):
    """The schema entry of a dotted vehicle path (a :class:`Num` for a numeric key, a kind name
    or a choice otherwise), or None for a path the schema does not have."""
    parts = path.split(".")
    if len(parts) == 1:
        return SECTIONS[""].get(parts[0])
    if parts[0].startswith("stage") and parts[0][5:].isdigit():
        if len(parts) == 2:
            return STAGE_KEYS.get(parts[1])
        return STAGE_SUBSECTIONS.get(parts[1], {}).get(parts[2]) if len(parts) == 3 else None
    return SECTIONS.get(parts[0], {}).get(parts[1]) if len(parts) == 2 else None


def _one_line(text):
    return " ".join(str(text).split())


def regular_file(path, owner, key, kind):
    """Refuse anything but an existing regular file (a FIFO or a device would block or never end;
    checked before opening it). InputError naming ``owner`` (the file that names it) and ``key``."""
    try:
        st = os.stat(path)
    except OSError as err:
        raise InputError(owner, key, f"an existing {kind} ({path}: {err.strerror})") from None
    mode = st.st_mode
    if not stat.S_ISREG(mode):
        what = ("a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode)
                else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "not a regular file")
        raise InputError(owner, key, f"a regular {kind} ({path} is {what})")
    return st


_TABLES = {}
"""{(path, mtime, key): table} of the tables read, at most :data:`_TABLES_KEPT` (Monte Carlo runs
share the vehicle's tables; a pickled :class:`Vehicle` carries its own along, so that a worker
process finds them here without parsing them again, nor importing pandas)."""
_TABLES_KEPT = 64


def _read_table(path, mtime, key):
    """One CSV table, read and checked (:func:`_parse_table`) once per (path, mtime, key)."""
    entry = (path, mtime, key)
    if entry not in _TABLES:
        table = _parse_table(path, key)
        if len(_TABLES) >= _TABLES_KEPT:
            del _TABLES[next(iter(_TABLES))]          # the oldest
        _TABLES[entry] = table
    return _TABLES[entry]


def _parse_table(path, key):
    """Read and check one CSV table: {column: float array}."""
    import pandas as pd

    ranges, increasing = TABLE_COLUMNS[key]
    columns = tuple(ranges)
    try:
        df = pd.read_csv(path, comment="#", skipinitialspace=True)
    except (OSError, ValueError, pd.errors.ParserError) as err:
        raise InputError(path, key, f"a readable CSV table ({_one_line(err)})") from None
    for col in df.columns:
        if unit_of(str(col)) is None:
            raise InputError(path, col, "column names must end in a unit suffix (e.g. _m, _deg, _coeff)")
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise InputError(path, missing[0], f"a column named {missing[0]!r} (needs {', '.join(columns)})")
    if len(df) < 2:
        raise InputError(path, key, "at least two rows")
    out = {}
    for col, limits in ranges.items():
        x = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
        bad = ~np.isfinite(x) | ~((x > limits.lo) if limits.lo_open else (x >= limits.lo)) | ~(x <= limits.hi)
        if bad.any():
            row = int(np.argmax(bad))
            cell = df[col].iloc[row]
            cell = repr(cell) if isinstance(cell, str) else repr(float(cell))
            raise InputError(path, col, f"expected finite numbers in {limits.interval(unit_of(col))} in every "
                                        f"row, got {cell} in row {row + 1}")
        out[col] = x
    x = out[increasing]
    if np.any(np.diff(x) <= 0):
        bad = int(np.argmax(np.diff(x) <= 0)) + 1
        raise InputError(path, increasing, f"strictly increasing values (row {bad + 1} is {x[bad]:g} after {x[bad - 1]:g})")
    if key == "aero_table" and np.any(out["ca_base_coeff"] > out["ca_power_off_coeff"]):
        row = int(np.argmax(out["ca_base_coeff"] > out["ca_power_off_coeff"]))
        raise InputError(path, "ca_base_coeff", "at most ca_power_off_coeff (the power-on axial coefficient "
                                                "ca_power_off_coeff - ca_base_coeff must be >= 0), got "
                                                f"{out['ca_base_coeff'][row]:g} > {out['ca_power_off_coeff'][row]:g} "
                                                f"in row {row + 1}")
    if key == "thrust_table" and not np.trapezoid(out["thrust_vac_kN"], out["t_s"]) > 0:
        raise InputError(path, "thrust_vac_kN", "some positive thrust (the integral of thrust_vac_kN over t_s "
                                                "is 0: the motor would never burn its propellant)")
    return out


def _check(file, path, value, kind):
    if isinstance(kind, Num):
        if not kind.accepts(value):
            raise InputError(file, path, f"expected {kind.expected(unit_of(path.rsplit('.', 1)[-1]))}, got {value!r}")
        return
    check, expected = KINDS[kind] if isinstance(kind, str) else kind
    if not check(value):
        raise InputError(file, path, f"expected {expected}, got {value!r}")


def _check_section(file, prefix, section, spec, optional=()):
    if not isinstance(section, dict):
        raise InputError(file, prefix, "expected a table [" + prefix + "]")
    for key in section:
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(section[key], dict) and not prefix:
            continue
        if unit_of(key) is None:
            raise InputError(file, path, "keys must end in a unit suffix (e.g. _m, _kg, _deg, _s, _scale)")
        if key not in spec:
            raise InputError(file, path, "an unknown key (allowed: " + ", ".join(sorted(spec)) + ")")
        _check(file, path, section[key], spec[key])
    for key in spec:
        if key not in section and key not in optional:
            raise InputError(file, f"{prefix}.{key}" if prefix else key, "a required key that is missing")


def _validate_aircraft(file, data):
    """Check an aircraft's vehicle dictionary (bellerophon/vehicle/aircraft_schema.py); 0 stages."""
    sections = dict(AIRCRAFT_SECTIONS, derivatives=DERIVATIVES_SECTION)
    for name, spec in sections.items():
        optional = AIRCRAFT_OPTIONAL.get(name, ())
        if name == "":
            _check_section(file, "", data, spec, optional=optional)
        elif name not in data:
            if name in AIRCRAFT_OPTIONAL_SECTIONS or name == "derivatives":
                continue
            raise InputError(file, name, f"a required table [{name}] that is missing")
        else:
            _check_section(file, name, data[name], spec, optional)
    extra = set(data) - set(sections) - {"name", "description", "kind"}
    if extra:
        raise InputError(file, sorted(extra)[0], "an unknown table or key of an aircraft (allowed: "
                                                 + ", ".join(s for s in sections if s) + ")")

    def error(key, expected):
        raise InputError(file, key, f"expected {expected}")
    cross_checks(file, data, error)
    return 0


def _validate(file, data):
    """Check every section and key of a vehicle dictionary; return the number of stages (0 for
    an aircraft)."""
    if data.get("kind") == "aircraft":
        return _validate_aircraft(file, data)
    for name, spec in SECTIONS.items():
        if name == "":
            _check_section(file, "", data, spec, optional=("description", "kind"))
        elif name not in data:
            if name in OPTIONAL_SECTIONS:
                continue
            raise InputError(file, name, f"a required table [{name}] that is missing")
        else:
            _check_section(file, name, data[name], spec, SECTION_OPTIONAL.get(name, ()))
    n = 0
    while f"stage{n + 1}" in data:
        n += 1
        prefix = f"stage{n}"
        stage = data[prefix]
        subs = {k: v for k, v in stage.items() if isinstance(v, dict)}
        _check_section(file, prefix, {k: v for k, v in stage.items() if k not in subs}, STAGE_KEYS, STAGE_OPTIONAL)
        for sub, spec in STAGE_SUBSECTIONS.items():
            if sub not in subs:
                raise InputError(file, f"{prefix}.{sub}", f"a required table [{prefix}.{sub}] that is missing")
            _check_section(file, f"{prefix}.{sub}", subs[sub], spec, SUBSECTION_OPTIONAL.get(sub, ()))
        for sub in subs:
            if sub not in STAGE_SUBSECTIONS:
                raise InputError(file, f"{prefix}.{sub}", "an unknown table (allowed: " + ", ".join(STAGE_SUBSECTIONS) + ")")
        if ("thrust_vac_kN" in stage) == ("thrust_table" in stage):
            raise InputError(file, f"{prefix}.thrust_vac_kN", "exactly one of thrust_vac_kN or thrust_table")
        needed = {"delay": "ignition_delay_s", "time": "ignition_time_s", "apoapsis": "ignition_apoapsis_lead_ratio"}
        mode = stage["ignition_mode"]
        if mode in needed and needed[mode] not in stage:
            raise InputError(file, f"{prefix}.{needed[mode]}", f"required with ignition_mode = {mode!r}")
        if (mode == "release") != (n == 1):
            raise InputError(file, f"{prefix}.ignition_mode", "'release' for stage1 and only for stage1")
        if stage.get("steering_mode", "pitch_program") == "linear_tangent":
            if "steering_aim_mode" not in stage:
                raise InputError(file, f"{prefix}.steering_aim_mode", "required with steering_mode = 'linear_tangent' "
                                                             "(one of " + " | ".join(GUIDANCE_AIMS) + ")")
            for key in SECTION_OPTIONAL["guidance"]:
                if key not in data["guidance"]:
                    raise InputError(file, f"guidance.{key}", f"required once a stage flies closed loop "
                                                              f"({prefix}.steering_mode = 'linear_tangent')")
    if n == 0:
        raise InputError(file, "stage1", "at least one table [stage1]")
    for k in range(1, n + 1):
        stage = data[f"stage{k}"]
        if stage.get("steering_mode") == "linear_tangent" and stage["steering_aim_mode"] == "coast_apoapsis" and \
                (k == n or data[f"stage{k + 1}"]["ignition_mode"] != "apoapsis"):
            raise InputError(file, f"stage{k}.steering_aim_mode", "'insertion' here: 'coast_apoapsis' needs a next "
                                                                  "stage with ignition_mode = 'apoapsis'")
    for k in range(1, n):
        for key in SPENT_KEYS:
            if key not in data[f"stage{k}"]:
                raise InputError(file, f"stage{k}.{key}", "a required key for a stage that separates (every stage "
                                                          "but the last falls to the ground, docs/model.md §6.3)")
    extra = set(data) - set(SECTIONS) - {f"stage{k}" for k in range(1, n + 1)} - {"name", "description", "kind"}
    if extra:
        raise InputError(file, sorted(extra)[0], "an unknown table or key (stages must be numbered stage1, stage2, ...)")
    if data["fairing"]["jettison_stage_count"] > n:
        raise InputError(file, "fairing.jettison_stage_count", f"expected an integer in [1, {n}] (a stage number), "
                                                               f"got {data['fairing']['jettison_stage_count']!r}")
    return n


@dataclass(frozen=True)
class Vehicle:
    """A validated vehicle: raw file values (file units) plus the loaded CSV tables."""

    source: Path
    data: dict
    n_stages: int
    base: Path | None = None        # the file this one extends (``extends_file``), if any

    def __getstate__(self):
        """Pickled with the tables read for it (:data:`_TABLES`)."""
        files = {str(self.source.parent / self.get(p)) for p in self._table_paths()}
        return dict(self.__dict__, _tables={k: t for k, t in _TABLES.items() if k[0] in files})

    def __setstate__(self, state):
        state = dict(state)
        for entry, table in state.pop("_tables", {}).items():
            _TABLES.setdefault(entry, table)
        self.__dict__.update(state)

    def get(self, path):
        """Value at a dotted path (``stage1.tvc.limit_deg``), in the file's unit."""
        node = self.data
        for part in path.split("."):
            if not isinstance(node, dict) or part not in node:
                raise InputError(self.source, path, "an existing key of the vehicle file")
            node = node[part]
        return node

    def numeric_paths(self):
        """Dotted paths of every scalar numeric key: the ones a campaign may disperse."""
        out = []

        def walk(node, prefix):
            for key, value in node.items():
                path = f"{prefix}.{key}" if prefix else key
                if isinstance(value, dict):
                    walk(value, path)
                elif is_number(value):
                    out.append(path)
        walk(self.data, "")
        return out

    def with_overrides(self, overrides, origin=None):
        """A new, re-validated Vehicle with ``{dotted path: value}`` applied."""
        data = _copy_tree(self.data)
        for path, value in overrides.items():
            node = data
            parts = path.split(".")
            for part in parts[:-1]:
                if not isinstance(node.get(part), dict):
                    raise InputError(origin or self.source, path, "a dotted path to an existing key of the vehicle file")
                node = node[part]
            if parts[-1] not in node and not _optional_key(path):
                raise InputError(origin or self.source, path, "a dotted path to an existing key of the vehicle file")
            node[parts[-1]] = value
        n = _validate(origin or self.source, data)
        vehicle = Vehicle(self.source, data, n, self.base)
        vehicle.tables()
        return vehicle

    def table(self, path):
        """The CSV table named at ``path`` (e.g. ``stage1.aero.aero_table``) as {column: array}."""
        file = self.source.parent / self.get(path)
        key = path.rsplit(".", 1)[-1]
        mtime = regular_file(file, self.source, path, "CSV file").st_mtime_ns
        return _read_table(str(file), mtime, key)

    @property
    def flight_time_limit_s(self):
        """The longest flight [s]: ``simulation.max_flight_time_s`` (launcher) or
        ``simulation.duration_s`` (aircraft)."""
        return float(self.get("simulation.duration_s" if self.kind == "aircraft" else "simulation.max_flight_time_s"))

    @property
    def kind(self):
        """``launcher`` (the default) or ``aircraft``."""
        return self.data.get("kind", "launcher")

    def tables(self):
        """Every table of the vehicle, read and checked (raises InputError on the first bad one)."""
        return {p: self.table(p) for p in self._table_paths()}

    def _table_paths(self):
        if self.kind == "aircraft":
            return ["environment.wind_table", "pilot.input_table"]
        paths = ["environment.wind_table", "guidance.steering_table"]
        for k in range(1, self.n_stages + 1):
            paths.append(f"stage{k}.aero.aero_table")
            if "thrust_table" in self.data[f"stage{k}"]:
                paths.append(f"stage{k}.thrust_table")
        return paths


def _copy_tree(node):
    """A copy of a parsed vehicle file: its tables and arrays copied, the values (immutable
    scalars and strings) shared; a third of ``copy.deepcopy``'s time, paid once per Monte Carlo run."""
    if isinstance(node, dict):
        return {key: _copy_tree(value) for key, value in node.items()}
    if isinstance(node, list):
        return [_copy_tree(value) for value in node]
    return node


def _optional_key(path):
    parts = path.split(".")
    if len(parts) == 2 and parts[1] in AIRCRAFT_OPTIONAL.get(parts[0], ()):
        return True
    if len(parts) == 3 and parts[0].startswith("stage"):
        return parts[2] in SUBSECTION_OPTIONAL.get(parts[1], ())
    if len(parts) != 2:
        return False
    if parts[0].startswith("stage"):
        return parts[1] in STAGE_OPTIONAL
    return parts[1] in SECTION_OPTIONAL.get(parts[0], ())


def read_toml(file, kind):
    """(parsed TOML, text) of ``file``; an unreadable file or a syntax error is an InputError."""
    regular_file(file, file, "(file)", f"{kind} file")
    try:
        text = Path(file).read_text()
    except (OSError, UnicodeDecodeError) as err:
        raise InputError(file, "(file)", f"a readable {kind} file ({getattr(err, 'strerror', None) or _one_line(err)})") from None
    try:
        return tomllib.loads(text), text
    except tomllib.TOMLDecodeError as err:
        raise InputError(file, "(TOML syntax)", f"valid TOML: {err}") from None


def load_vehicle(path=None):
    """Load and validate a vehicle directory (or its vehicle.toml); default: the shipped B1."""
    path = Path(path) if path is not None else DEFAULT_VEHICLE_DIR
    file = path / "vehicle.toml" if path.is_dir() else path
    data, _ = read_toml(file, "vehicle")
    data, base = _extend(file, data)
    n = _validate(file, data)
    vehicle = Vehicle(file.resolve(), data, n, base)
    vehicle.tables()
    return vehicle


def _merge(base, changes):
    """``base`` with the keys of ``changes`` put in, table by table (TOML tables nest)."""
    out = dict(base)
    for key, value in changes.items():
        out[key] = _merge(base[key], value) if isinstance(value, dict) and isinstance(base.get(key), dict) else value
    return out


def _extend(file, data):
    """A vehicle file with ``extends_file = "vehicle.toml"`` is that file (in the same directory,
    so that both read the same CSV tables) with this file's keys put in, table by table: a
    second case of one vehicle without a second copy of its data. The base may not extend another.
    Returns (merged data, the base's path or None)."""
    if "extends_file" not in data:
        return data, None
    ref = data["extends_file"]
    if not isinstance(ref, str) or "/" in ref or "\\" in ref:
        raise InputError(file, "extends_file", f"a vehicle file name in {file.parent} (same directory), got {ref!r}")
    base_file = file.parent / ref
    if base_file.resolve() == file.resolve():
        raise InputError(file, "extends_file", "another vehicle file (it names this one)")
    base, _ = read_toml(base_file, "vehicle")
    if "extends_file" in base:
        raise InputError(file, "extends_file", f"a vehicle file that extends no other ({base_file} extends "
                                                f"{base['extends_file']!r})")
    return _merge(base, {k: v for k, v in data.items() if k != "extends_file"}), base_file.resolve()


def parse_override(text):
    """'stage1.isp_vac_s=285' -> ('stage1.isp_vac_s', 285.0); the value is read as TOML."""
    if "=" not in text:
        raise InputError(None, text, "--set KEY=VALUE with a dotted key, e.g. stage1.isp_vac_s=285")
    key, raw = (s.strip() for s in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value
