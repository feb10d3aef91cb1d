"""Campaign files (``campaigns/*.toml``): what to fly, how many times, and what to vary.

A campaign names a vehicle directory, a run count, a master seed, a requirement and a list of
dispersions. Each dispersion addresses one scalar numeric key of the vehicle file by its dotted
path (``stage1.isp_vac_s``, ``stage2.mass_properties.cg_offset_y_m``) and says how to perturb it::

    [campaign]
    name = "default"
    vehicle = "../trajectories/b1"    # relative to this file (then to the cwd, then the repository)
    runs = 1000                       # run 0 is the undispersed nominal
    seed = 20240611                   # master seed: run k's inputs depend only on (seed, k, path)
    sampling = "random"               # random | lhs (Latin hypercube over runs 1..runs-1)
    run_timeout_s = 60.0              # wall-time budget of one flight (bellerophon.montecarlo.worker)

    [requirement]
    success_ratio = 0.9986            # required probability of success
    confidence_ratio = 0.90           # confidence at which it must be demonstrated
    statuses = ["orbit"]              # flight statuses that can count as a success
    [requirement.min]                 # lower bounds on summary columns (results.requirement)
    periapsis_alt_km = 300.0
    [requirement.max]                 # upper bounds (optional)
    tvc_saturated_time_s = 5.0

    [set]                             # optional: vehicle keys every run flies (run 0 included)
    stage2.steering_mode = "linear_tangent"

    [[dispersion]]
    path = "stage1.isp_vac_s"
    dist = "normal"                   # normal (truncated) | uniform | choice
    mode = "scale"                    # add: nominal + d | scale: nominal * (1 + d) | set: d
    sigma = 0.005                     # 1 sigma of d: in the key's unit for add, a fraction for scale
    clip_sigma = 3.0                  # truncation, in sigmas (default 3)

The perturbation ``d`` is drawn from the distribution (:mod:`bellerophon.montecarlo.distributions`:
normal: ``sigma * z`` with ``z`` a standard normal truncated at ``±clip_sigma``; uniform:
``low + u (high - low)``, or ``half_width`` for ``low = -high``; choice: one of ``values``,
optionally with ``weights``) and applied to the file's nominal value by the mode. The value
actually flown, in the key's file unit, is the input column of ``runs.parquet`` and is named by
the dotted path itself, so the unit suffix stays at the end.

Everything is checked at load, before any run starts: an unknown table or key, a missing key, a
path that is not a numeric key of the vehicle, a negative sigma, an unknown distribution or mode,
malformed TOML, more runs than one campaign may hold (:data:`~bellerophon.montecarlo.runset.MAX_RUNS`;
:data:`~bellerophon.montecarlo.sampling.LHS_MAX_RUNS` for a Latin hypercube). The ``[requirement]``
table is read by :func:`bellerophon.results.requirement.parse_requirement`. Each problem is one
:class:`~bellerophon.errors.InputError` naming the campaign file and the key.
"""
from __future__ import annotations

import dataclasses
import difflib
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

from bellerophon.errors import InputError
from bellerophon.checks import number, require, unknown
from bellerophon.montecarlo.distributions import REGISTRY, parameter_keys, where
from bellerophon.results.requirement import Requirement, parse_requirement
from bellerophon.montecarlo.runset import MAX_RUNS
from bellerophon.montecarlo.sampling import LHS_MAX_RUNS

REPO_ROOT = Path(__file__).resolve().parents[2]
DEFAULT_CAMPAIGN = Path("campaigns") / "default.toml"

MODES = ("add", "scale", "set")
SAMPLINGS = ("random", "lhs")

_CAMPAIGN_KEYS = {"name", "description", "vehicle", "runs", "seed", "sampling", "run_timeout_s",
                  "chunk_runs_count", "extends_file"}
_OUTPUT_KEYS = {"history_dt_s"}
_DISPERSION_KEYS = {"path", "dist", "mode", "description"}

__all__ = ["Campaign", "Dispersion", "Requirement", "load_campaign", "MODES", "SAMPLINGS"]


@dataclass(frozen=True)
class Dispersion:
    """One dispersed vehicle key.

    Parameters
    ----------
    path : str
        Dotted path of a scalar numeric key of the vehicle file; also the input column's name.
    distribution : object
        One of :data:`bellerophon.montecarlo.distributions.REGISTRY`'s classes: draws ``d``.
    mode : str
        ``add`` (nominal + d), ``scale`` (nominal * (1 + d)) or ``set`` (d itself).
    nominal : float
        The vehicle file's value (flown by run 0).
    """

    path: str
    distribution: object
    mode: str = "add"
    nominal: float = 0.0
    description: str = ""

    @property
    def dist(self):
        """The distribution's name (``normal``, ``uniform``, ``choice``)."""
        return self.distribution.name

    @property
    def column(self):
        """Name of the input column: the dotted path (keeps the unit suffix at the end)."""
        return self.path

    def perturbation(self, u):
        """Perturbation(s) ``d`` for uniform(s) ``u`` in (0, 1)."""
        return self.distribution.draw(u)

    def apply(self, d):
        """Value flown for perturbation(s) ``d`` (scalar or array), in the key's file unit."""
        if self.mode == "add":
            return self.nominal + d
        if self.mode == "scale":
            return self.nominal * (1.0 + d)
        return d + 0.0

    def describe(self):
        """One line for the manifest: how this input was drawn."""
        app = {"add": "added to", "scale": "relative, multiplying", "set": "replacing"}[self.mode]
        text = f"dispersed {self.path}: {self.distribution.describe()}, {app} the nominal {self.nominal:g}"
        return text + (f"; {self.description}" if self.description else "")


@dataclass(frozen=True)
class Campaign:
    """A loaded, validated campaign (with its vehicle).

    ``sampling`` is ``random`` or ``lhs`` for a campaign file, and ``grid`` for a parameter sweep
    built from the command line (:mod:`bellerophon.studies.sweep`), whose ``dispersions`` are
    its grid axes (:class:`~bellerophon.studies.sweep.GridAxis`) and whose ``source`` is None.
    """

    source: Path | None
    name: str
    vehicle: object
    runs: int
    seed: int
    dispersions: tuple
    requirement: Requirement = field(default_factory=Requirement)
    sampling: str = "random"
    run_timeout_s: float | None = 60.0
    history_dt_s: float | None = None
    chunk_runs: int | None = None
    description: str = ""
    text: str = ""
    base: Path | None = None

    @property
    def sha256(self):
        """SHA-256 of the campaign file's text (as loaded)."""
        return hashlib.sha256(self.text.encode()).hexdigest()

    @property
    def columns(self):
        """Input column names, in campaign order."""
        return [d.column for d in self.dispersions]

    def files(self):
        """Every file a flight of this campaign reads: the campaign file, ``vehicle.toml`` and each
        CSV table the vehicle names (in that order, each once)."""
        out = [Path(self.source)] if self.source is not None else []
        out += [self.base] if self.base is not None else []
        out.append(Path(self.vehicle.source))
        out += [self.vehicle.base] if self.vehicle.base is not None else []
        out += [Path(self.vehicle.source).parent / self.vehicle.get(p) for p in self.vehicle.tables()]
        return list(dict.fromkeys(out))

    def replace(self, **changes):
        """A copy with some fields changed (``runs``, ``seed``...); the original is untouched."""
        return dataclasses.replace(self, **changes)

    def overrides(self, inputs_row):
        """``{path: value}`` for one row of the inputs table, typed as the vehicle file's values."""
        out = {}
        for d in self.dispersions:
            value = float(inputs_row[d.column])
            if isinstance(d.nominal, int) and value.is_integer():
                value = int(value)     # count keys stay integers when the draw is integral
            out[d.path] = value
        return out

    def apply(self, inputs_row):
        """The vehicle flown for one row of the inputs table (the original vehicle is untouched)."""
        return self.vehicle.with_overrides(self.overrides(inputs_row), origin=self.source)


# --- loading ----------------------------------------------------------------------------------

def _resolve_vehicle_dir(file, text_value):
    """Vehicle directory named in a campaign: relative to the campaign file, the cwd, the repo."""
    raw = Path(text_value).expanduser()
    if raw.is_absolute():
        return raw
    candidates = [file.parent / raw, Path.cwd() / raw, REPO_ROOT / raw]
    for c in candidates:
        if c.exists():
            return c.resolve()
    return candidates[0]


def _load_dispersion(file, i, table, vehicle, numeric_paths):
    """One [[dispersion]] table: the generic keys here, the distribution's own in its class."""
    if not isinstance(table, dict):
        raise InputError(file, f"dispersion[{i}]", "a table [[dispersion]] with path, dist and its parameters")
    params = parameter_keys()
    unknown(file, f"dispersion[{i}].", table, _DISPERSION_KEYS | params)
    path = require(file, table, "path", f"dispersion[{i}].")
    if not isinstance(path, str):
        raise InputError(file, f"dispersion[{i}].path", f"a dotted key path string, got {path!r}")
    w = where(i, table)
    if path not in numeric_paths:
        near = difflib.get_close_matches(path, numeric_paths, n=1, cutoff=0.6)
        hint = f"; did you mean {near[0]!r}?" if near else ""
        raise InputError(file, f"{w}.path", f"a scalar numeric key of {vehicle.source}{hint}")
    dist = require(file, table, "dist", w + ".")
    if dist not in REGISTRY:
        raise InputError(file, f"{w}.dist", f"one of {', '.join(REGISTRY)}, got {dist!r}")
    mode = table.get("mode", "add")
    if mode not in MODES:
        raise InputError(file, f"{w}.mode", f"one of {', '.join(MODES)}, got {mode!r}")
    description = table.get("description", "")
    if not isinstance(description, str):
        raise InputError(file, f"{w}.description", "a string")
    cls = REGISTRY[dist]
    for key in table:
        if key in params and key not in cls.keys:
            raise InputError(file, f"{w}.{key}", f"not a parameter of dist = {dist!r} (it takes "
                             + ", ".join(sorted(cls.keys)) + ")")
    return Dispersion(path=path, distribution=cls.from_table(file, i, table), mode=mode,
                      nominal=vehicle.get(path), description=description)


def _extend(file, data, text):
    """A campaign with ``[campaign] extends_file = "default.toml"`` takes every top-level table
    of that campaign (relative to this file) that it does not give itself, and the keys of its
    [campaign] table that it does not set; the base may not extend another. Returns (merged
    data, this file's text, the base's path or None, the file its ``vehicle`` is relative to); the
    base's content enters the manifest's input-file hashes (:meth:`Campaign.input_files`)."""
    from bellerophon.vehicle import read_toml

    camp = data.get("campaign")
    if not isinstance(camp, dict):
        raise InputError(file, "campaign", "a table [campaign] with vehicle, runs and seed")
    if "extends_file" not in camp:
        return data, text, None, file
    ref = camp["extends_file"]
    if not isinstance(ref, str):
        raise InputError(file, "campaign.extends_file", f"a campaign file name relative to {file.parent}, got {ref!r}")
    base_file = (file.parent / ref).resolve()
    if base_file == file.resolve():
        raise InputError(file, "campaign.extends_file", "another campaign file (it names this one)")
    base, base_text = read_toml(base_file, "campaign")
    if not isinstance(base.get("campaign"), dict):
        raise InputError(base_file, "campaign", "a table [campaign] with vehicle, runs and seed")
    if "extends_file" in base["campaign"]:
        raise InputError(file, "campaign.extends_file", f"a campaign that extends no other ({base_file} extends "
                                                        f"{base['campaign']['extends_file']!r})")
    merged = {**base, **{k: v for k, v in data.items() if k != "campaign"}}
    merged["campaign"] = {**base["campaign"], **{k: v for k, v in camp.items() if k != "extends_file"}}
    origin = file if "vehicle" in camp else base_file
    return merged, text, base_file, origin


def _dotted(table, prefix=""):
    """{'stage2': {'steering_mode': v}} -> {'stage2.steering_mode': v} (TOML dotted keys nest)."""
    out = {}
    for key, value in table.items():
        path = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(_dotted(value, path + "."))
        else:
            out[path] = value
    return out


def load_campaign(path, vehicle=None, extra_columns=()):
    """Load and validate a campaign file.

    Parameters
    ----------
    path : str or Path
        The campaign TOML file.
    vehicle : Vehicle, optional
        Use this vehicle instead of loading the one the campaign names.
    extra_columns : sequence of str
        The summary columns the runs' flight function adds (its ``extra_columns``: with
        ``montecarlo --margins``, ``flight_with_margins.extra_columns``), which the requirement
        may then bound (:func:`bellerophon.results.requirement.parse_requirement`).

    Returns
    -------
    Campaign

    Raises
    ------
    InputError
        Naming the campaign file and the key, for any problem (before anything runs).
    """
    from bellerophon.vehicle import load_vehicle, read_toml

    file = Path(path)
    data, text = read_toml(file, "campaign")
    data, text, base, vehicle_origin = _extend(file, data, text)

    unknown(file, "", data, {"campaign", "set", "requirement", "dispersion", "outputs"})
    camp = data.get("campaign")
    unknown(file, "campaign.", camp, _CAMPAIGN_KEYS)
    name = camp.get("name", file.stem)
    description = camp.get("description", "")
    for key, v in (("name", name), ("description", description)):
        if not isinstance(v, str):
            raise InputError(file, f"campaign.{key}", f"a string, got {v!r}")
    vehicle_ref = require(file, camp, "vehicle", "campaign.")
    if not isinstance(vehicle_ref, str):
        raise InputError(file, "campaign.vehicle", "a vehicle directory (string), relative to the campaign file")
    runs = number(file, "campaign.runs", require(file, camp, "runs", "campaign."), minimum=1, integer=True)
    if runs > MAX_RUNS:
        raise InputError(file, "campaign.runs", f"at most {MAX_RUNS:,} runs in one campaign, got {runs:,}")
    seed = number(file, "campaign.seed", require(file, camp, "seed", "campaign."), minimum=0, integer=True)
    sampling = camp.get("sampling", "random")
    if sampling not in SAMPLINGS:
        raise InputError(file, "campaign.sampling", f"one of {', '.join(SAMPLINGS)}, got {sampling!r}")
    if sampling == "lhs" and runs > LHS_MAX_RUNS:
        raise InputError(file, "campaign.runs", f"at most {LHS_MAX_RUNS:,} runs with sampling = 'lhs' (a Latin "
                         f"hypercube keeps one permutation of all runs per dispersion), got {runs:,}")
    timeout = camp.get("run_timeout_s", 60.0)
    timeout = float(number(file, "campaign.run_timeout_s", timeout, minimum=0.0, strict=True, allow_inf=True))
    timeout = None if math.isinf(timeout) else timeout
    chunk = camp.get("chunk_runs_count")
    if chunk is not None:
        chunk = number(file, "campaign.chunk_runs_count", chunk, minimum=1, integer=True)

    outputs = data.get("outputs", {})
    if not isinstance(outputs, dict):
        raise InputError(file, "outputs", "a table [outputs]")
    unknown(file, "outputs.", outputs, _OUTPUT_KEYS)
    history_dt = outputs.get("history_dt_s")
    if history_dt is not None:
        history_dt = float(number(file, "outputs.history_dt_s", history_dt, minimum=0.0, strict=True))

    if vehicle is None:
        vehicle_dir = _resolve_vehicle_dir(vehicle_origin, vehicle_ref)
        if not vehicle_dir.exists():
            raise InputError(file, "campaign.vehicle", f"an existing vehicle directory (no {vehicle_dir}; "
                             "relative paths are taken from the campaign file's directory)")
        vehicle = load_vehicle(vehicle_dir)
    fixed = data.get("set", {})
    if not isinstance(fixed, dict):
        raise InputError(file, "set", "a table [set] of vehicle keys and the values every run flies")
    if fixed:
        vehicle = vehicle.with_overrides(_dotted(fixed), origin=file)
    numeric_paths = vehicle.numeric_paths()

    dispersions = data.get("dispersion", [])
    if not isinstance(dispersions, list):
        raise InputError(file, "dispersion", "an array of tables [[dispersion]]")
    loaded, seen = [], {}
    for i, table in enumerate(dispersions):
        d = _load_dispersion(file, i, table, vehicle, numeric_paths)
        if d.path in seen:
            raise InputError(file, f"dispersion[{i}] ({d.path}).path",
                             f"a path not already dispersed (dispersion[{seen[d.path]}] has it)")
        seen[d.path] = i
        loaded.append(d)

    requirement = parse_requirement(file, data.get("requirement", {}), vehicle.n_stages,
                                    extra_columns=extra_columns, margin_limits=vehicle.data.get("margins"))
    return Campaign(source=file.resolve(), name=name, vehicle=vehicle, runs=runs, seed=seed,
                    dispersions=tuple(loaded), requirement=requirement, sampling=sampling,
                    run_timeout_s=timeout, history_dt_s=history_dt, chunk_runs=chunk,
                    description=description, text=text, base=base)


def resolve_campaign(path):
    """A campaign file: as given (relative to the cwd), else relative to the repository root
    (None: :data:`DEFAULT_CAMPAIGN`)."""
    p = Path(path if path is not None else DEFAULT_CAMPAIGN).expanduser()
    if p.is_absolute() or p.exists():
        return p
    alt = REPO_ROOT / p
    return alt if alt.exists() else p
