"""Vehicle files: ``vehicle.toml`` plus CSV tables, loaded, validated and overridden by path.

A :class:`Vehicle` keeps the values exactly as written in the file (file units, unit-suffixed
keys), so that a dotted path such as ``stage1.isp_vac_s`` means the same thing in the vehicle
file, in ``--set`` overrides and in campaign dispersions. Conversion to SI happens once, in
:mod:`bellerophon.params`. Every problem is reported as an :class:`~bellerophon.errors.InputError`
naming the file, the key and the expected form, on one line.

:func:`load_vehicle` reads a vehicle (and the file it extends), checks it against the schema of
its kind (:mod:`~bellerophon.vehicle.launcher_schema`, :mod:`~bellerophon.vehicle.aircraft_schema`:
a physical range for every numeric key and every CSV column) and applies overrides. The same
checks apply to ``--set`` overrides and to campaign dispersions (:meth:`Vehicle.with_overrides`).
A value outside its range reads ``vehicle.toml: stage1.isp_vac_s: expected a number in [50, 500]
s, got 1e+308``. A file that is not a regular file (a FIFO, a directory, ``/dev/zero``) is refused
before it is opened.
"""
import difflib
import os
import stat
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bellerophon.errors import InputError
from bellerophon.units import unit_of

from . import aircraft_schema, launcher_schema
from .schema import WIND_TABLE, is_number

DEFAULT_VEHICLE_DIR = Path(__file__).resolve().parents[2] / "trajectories" / "b1"
SCHEMAS = {"launcher": launcher_schema, "aircraft": aircraft_schema}
"""The schema module of each vehicle kind: ``validate(file, data)`` and ``optional_paths(data)``."""
TABLE_COLUMNS = dict(launcher_schema.TABLES, wind_table=WIND_TABLE, input_table=aircraft_schema.PILOT_TABLE)
"""Every CSV table: table key -> ({column: range in its unit}, column that must increase strictly)."""
NEAR_MATCH = 0.75
"""The least similarity (difflib ratio) of a path offered for an unknown override path."""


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
        return [path for path, value in _leaves(self.data) if is_number(value)]

    def with_overrides(self, overrides, origin=None):
        """A new, re-validated Vehicle with ``{dotted path: value}`` applied; InputErrors name
        ``origin`` (default: the vehicle file), and an unknown path names its nearest known ones."""
        data = _copy_tree(self.data)
        for path, value in overrides.items():
            node = data
            parts = path.split(".")
            for part in parts[:-1]:
                if not isinstance(node.get(part), dict):
                    raise _unknown_path(origin or self.source, path, data)
                node = node[part]
            if parts[-1] not in node and path not in set(_schema(data).optional_paths(data)):
                raise _unknown_path(origin or self.source, path, data)
            node[parts[-1]] = value
        n = _schema(data).validate(origin or self.source, data)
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


def _schema(data):
    """The schema module of a vehicle dictionary's kind (a kind that is neither fails the
    launcher schema's check of ``kind``)."""
    return SCHEMAS["aircraft" if data.get("kind") == "aircraft" else "launcher"]


def _leaves(node, prefix=""):
    """(dotted path, value) of every key of a vehicle dictionary that is not a table, in file order."""
    for key, value in node.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            yield from _leaves(value, path)
        else:
            yield path, value


def _unknown_path(origin, path, data):
    """The InputError of an override path the vehicle does not have, with the nearest paths it
    has or may add (a bare key is matched against the last part of each path)."""
    known = sorted({path for path, _ in _leaves(data)} | set(_schema(data).optional_paths(data)))
    scored = [(difflib.SequenceMatcher(None, path, k if "." in path else k.rsplit(".", 1)[-1]).ratio(), k)
              for k in known]
    best = max((score for score, _ in scored), default=0.0)
    near = [repr(k) for score, k in scored if score == best][:3] if best >= NEAR_MATCH else []
    hint = ""
    if near:
        hint = "; did you mean " + (near[0] if len(near) == 1 else ", ".join(near[:-1]) + " or " + near[-1]) + "?"
    return InputError(origin, path, f"a dotted path to an existing key of the vehicle file{hint}")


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


def load_vehicle(path=None, overrides=()):
    """Load and validate a vehicle directory (or its vehicle.toml; default: the shipped B1) and
    apply ``overrides``: ``KEY=VALUE`` strings as given to ``--set`` (read by
    :func:`parse_override` before the file, InputErrors naming ``--set``), or a mapping
    ``{dotted path: value}`` (InputErrors naming ``overrides``)."""
    if isinstance(overrides, str):
        overrides = (overrides,)
    if isinstance(overrides, Mapping):
        changes, origin = dict(overrides), "overrides"
    else:
        changes, origin = dict(parse_override(o) for o in overrides), "--set"
    path = Path(path) if path is not None else DEFAULT_VEHICLE_DIR
    file = path / "vehicle.toml" if path.is_dir() else path
    data, _ = read_toml(file, "vehicle")
    data, base = _extend(file, data)
    n = _schema(data).validate(file, data)
    vehicle = Vehicle(file.resolve(), data, n, base)
    vehicle.tables()
    return vehicle.with_overrides(changes, origin=origin) if changes else vehicle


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
    """'stage1.isp_vac_s=285' -> ('stage1.isp_vac_s', 285); the value is read as TOML (a bare
    word as a string). Without ``=`` (``--set KEY VALUE``, the value then a separate argument) or
    without a key or a value: an InputError naming ``--set`` that shows the expected form."""
    key, sep, raw = (s.strip() for s in str(text).partition("="))
    if not sep or not key or not raw:
        words = str(text).split()
        example = ("=".join(words) if not sep and len(words) == 2 else f"{key}=VALUE" if key and " " not in key
                   else "stage1.isp_vac_s=285")
        got = ("no '=' (a space instead of '=' makes the value a separate argument)" if not sep
               else "no key before '='" if not key else "no value after '='")
        raise InputError("--set", text, f"expected KEY=VALUE in one argument, e.g. --set {example}; got {got}")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value
