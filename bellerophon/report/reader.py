"""A ``bellerophon montecarlo`` run directory, read and checked: the runs table, the manifest
(each field the report reads has the type it should), the requirement (from the manifest, else
``summary.json``, else the default) and each run's verdict, as one :class:`CampaignResults`."""
import json
import re
import shlex
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from bellerophon.errors import InputError
from bellerophon.flight import output as schema
from bellerophon.results.requirement import Requirement, parse_requirement
from bellerophon.vehicle import load_vehicle


DEFAULT_REQUIREMENT = Requirement(success_ratio=0.9986, confidence_ratio=0.90, statuses=("orbit",),
                                  minimum={"periapsis_alt_km": 300.0})
"""Requirement used when neither manifest.json nor summary.json states one: the Purdue
criterion, periapsis altitude ≥ 300 km in 99.86 % of runs, demonstrated at 90 % confidence."""

RUN_COLUMNS = ("run_id", "status", "reason", "success", "failure_mode")
"""Columns of the runs table that are neither dispersed inputs nor flight outputs."""


@dataclass(frozen=True)
class CampaignResults:
    """A Monte Carlo output directory, read.

    Attributes
    ----------
    run_dir : pathlib.Path
        The directory.
    runs : pandas.DataFrame
        One row per run, sorted by ``run_id``, with ``success`` (bool) and ``failure_mode``
        ('' for a success) always present, and ``reason`` a string.
    manifest : dict
        ``manifest.json`` (empty when absent).
    history : pandas.DataFrame or None
        ``history.parquet`` (long format), when present.
    inputs : list of str
        Dispersed-input columns.
    requirement : bellerophon.results.requirement.Requirement
    requirement_source : str
        Where the requirement was read (``manifest.json``, ``summary.json`` or ``default``).
    campaign_file : str
        Campaign TOML the runs came from, as the manifest records it (``CAMPAIGN.toml``, a
        placeholder, when it does not).
    seed : int or None
        Master seed, as the manifest records it.
    n_stages : int
        The vehicle's stage count, as the manifest records it.
    vehicle_margins : dict or None
        The ``[margins]`` table of the vehicle the manifest names (:func:`vehicle_margins`).
    """

    run_dir: Path
    runs: pd.DataFrame
    manifest: dict
    history: pd.DataFrame | None
    inputs: list
    requirement: Requirement
    requirement_source: str
    campaign_file: str
    seed: int | None
    n_stages: int = 3
    vehicle_margins: dict | None = None

    @property
    def name(self):
        """Campaign name: the manifest's, else the campaign file's stem."""
        campaign = self.manifest.get("campaign")
        name = campaign.get("name") if isinstance(campaign, dict) else None
        return str(name or Path(self.campaign_file).stem)

    @property
    def dispersed(self):
        """The dispersed runs (run_id ≥ 1), over which the success statistics are taken (as
        in :mod:`bellerophon.results.stats`)."""
        return self.runs[self.runs["run_id"] != 0]

    @property
    def is_aircraft(self):
        """An aircraft's campaign (the manifest's ``n_stages`` is 0)."""
        return self.n_stages == 0

    @property
    def ended_as_planned(self):
        """The dispersed runs that ended as planned (status ``orbit``; an aircraft's ``completed``,
        :func:`bellerophon.flight.output.normal_end_status`): the population of the statistics,
        histograms, ellipses and sensitivities (a suborbital "periapsis" thousands of km below
        the surface would swamp them; such runs are counted as failure modes)."""
        d = self.dispersed
        return d[d["status"] == schema.normal_end_status(self.n_stages)]

    @property
    def key_output(self):
        """The output the sensitivities and the worst runs rank by: the periapsis for a
        launcher; for an aircraft the first column the requirement bounds from below, else the
        altitude change."""
        if not self.is_aircraft:
            return "periapsis_alt_km"
        return next(iter(self.requirement.minimum), "alt_change_m")

    @property
    def periapsis_min_km(self):
        """The requirement's minimum periapsis altitude [km], or None."""
        return self.requirement.minimum.get("periapsis_alt_km")


def _read_json(path):
    """A JSON file as a dict, {} when absent; InputError when unreadable."""
    if not path.is_file():
        return {}
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as err:
        raise InputError(path, path.name, f"a JSON file ({err})") from None
    if not isinstance(data, dict):
        raise InputError(path, path.name, "a JSON object")
    return data


def _read_table(path):
    """A Parquet or CSV table; InputError when unreadable."""
    try:
        return pd.read_parquet(path) if path.suffix == ".parquet" else pd.read_csv(path)
    except Exception as err:           # pyarrow and the CSV parser raise many kinds
        raise InputError(path, path.name, f"a table written by bellerophon montecarlo ({err})") from None


MANIFEST_FIELDS = {
    "campaign": (dict, "a JSON object (the campaign's name, file, seed, requirement and text)"),
    "campaign_file": (str, "a string (the campaign TOML file)"),
    "seed": (int, "an integer (the master seed)"),
    "inputs": (list, "a list of dispersed-input names"),
    "requirement": (dict, "a JSON object (the campaign's [requirement] table)"),
    "campaign.name": (str, "a string"),
    "campaign.file": (str, "a string (the campaign TOML file)"),
    "campaign.seed": (int, "an integer (the master seed)"),
    "campaign.requirement": (dict, "a JSON object (the campaign's [requirement] table)"),
    "campaign.text": (str, "a string (the campaign file's TOML)"),
}
"""Manifest keys the report reads -> (JSON type, what is expected); each is optional (absent
or null), but when present must have this type."""


def _check_manifest(manifest, manifest_file):
    """InputError naming the manifest file and the key when a field the report reads has the
    wrong type (``"seed": "abc"``, ``"requirement": 5``)."""
    campaign = manifest.get("campaign")
    for key, (kind, expected) in MANIFEST_FIELDS.items():
        outer, _, inner = key.partition(".")
        node = manifest if not inner else (campaign if isinstance(campaign, dict) else {})
        value = node.get(inner or outer)
        if value is None:
            continue
        if not isinstance(value, kind) or (kind is int and isinstance(value, bool)):
            raise InputError(manifest_file, key, f"expected {expected}, got {json.dumps(value)[:80]}")
    for i, item in enumerate(manifest.get("inputs") or []):
        name = item.get("column", item.get("path")) if isinstance(item, dict) else item
        if not isinstance(name, str):
            raise InputError(manifest_file, f"inputs[{i}]", "expected an input name (a string, or an object "
                                                           f"with a string column or path), got {json.dumps(item)[:80]}")


def _parse_requirement(req, file=None, n_stages=None, where="requirement", written=True):
    """A Requirement from a campaign's ``[requirement]`` table (``written=False``) or a copy that a
    campaign wrote into manifest.json or summary.json (which may also carry ``description`` and
    the short form {``periapsis_min_km``, ``success_rate``}); missing keys take the campaign
    defaults. Parsed and checked by the campaign's own parser
    (:func:`bellerophon.results.requirement.parse_requirement`): a bad value is an InputError
    naming ``file`` and the key."""
    return parse_requirement(file, req, n_stages, where=where, written=written)


def _requirement(manifest, summary, manifest_file, n_stages=None):
    """(Requirement, source): from the manifest's campaign (a ``requirement`` table, or the
    campaign file's TOML ``text``), else summary.json's ``requirement``, else the default; the
    bounds must name summary columns of a vehicle of ``n_stages`` stages."""
    campaign = manifest.get("campaign") if isinstance(manifest.get("campaign"), dict) else {}
    if isinstance(campaign.get("requirement"), dict):
        return (_parse_requirement(campaign["requirement"], manifest_file, n_stages, "campaign.requirement"),
                "manifest.json")
    if isinstance(campaign.get("text"), str):
        try:
            table = tomllib.loads(campaign["text"]).get("requirement", {})
        except tomllib.TOMLDecodeError as err:
            raise InputError(manifest_file, "campaign.text", f"the campaign file's TOML ({err})") from None
        return (_parse_requirement(table, manifest_file, n_stages, "campaign.text: requirement", written=False),
                "the campaign file copied into manifest.json")
    if isinstance(summary.get("requirement"), dict):
        return (_parse_requirement(summary["requirement"], Path(manifest_file).parent / "summary.json", n_stages),
                "summary.json")
    return DEFAULT_REQUIREMENT, "default"


def stage_count(columns, manifest=None, manifest_file=None):
    """Number of stages: the manifest's ``n_stages`` (recorded by ``bellerophon montecarlo``);
    for a directory whose manifest has none, from the ``isp_stage<k>_s`` columns (3 when there
    are none)."""
    n = (manifest or {}).get("n_stages")
    if n is not None:
        if not isinstance(n, int) or isinstance(n, bool) or n < 0:
            raise InputError(manifest_file, "n_stages", f"an integer >= 0 (the vehicle's stage count; 0: an "
                                                        f"aircraft), got {n!r}")
        return n
    ks = [int(m.group(1)) for c in columns if (m := re.fullmatch(r"isp_stage(\d+)_s", c))]
    return max(ks, default=3)


def _inputs(manifest, runs, n_stages):
    """Dispersed-input columns: the manifest's ``inputs`` (names, or dicts with ``column`` or
    ``path``), else every column that is neither a summary column nor in :data:`RUN_COLUMNS`."""
    listed = manifest.get("inputs")
    if isinstance(listed, list) and listed:
        names = [i.get("column", i.get("path")) if isinstance(i, dict) else i for i in listed]
        return [c for c in names if c in runs.columns]
    outputs = {c.name for c in schema.summary_columns(n_stages)} | set(RUN_COLUMNS)
    return [c for c in runs.columns if c not in outputs]


def _judge(runs, requirement, runs_file):
    """(success, failure_mode): the table's columns, else the requirement's verdict on it."""
    if {"success", "failure_mode"} <= set(runs.columns):
        return runs["success"].astype(bool), runs["failure_mode"].fillna("").astype(str)
    for col in list(requirement.minimum) + list(requirement.maximum):
        if col not in runs.columns:
            raise InputError(runs_file, col, "a column of the runs table (the requirement bounds it)")
    success, mode = requirement.evaluate(runs)
    if "success" in runs.columns:    # a failure the requirement does not explain: named by its status
        success = runs["success"].astype(bool)
        mode = mode.where(mode != "", runs["status"].astype(str)).where(~success, "")
    return success, mode


def load_run_dir(run_dir):
    """Read a ``bellerophon montecarlo`` output directory.

    Manifest keys read (all optional): ``campaign.requirement`` or the ``[requirement]`` table
    of ``campaign.text`` (else ``summary.json``'s ``requirement``, else
    :data:`DEFAULT_REQUIREMENT`), ``campaign.name``, ``inputs``, ``seed`` (or
    ``campaign.seed``) and ``campaign_file`` (or ``campaign.file``).

    Parameters
    ----------
    run_dir : str or pathlib.Path
        Holds ``runs.parquet`` (or ``runs.csv``), and optionally ``manifest.json``,
        ``summary.json`` and ``history.parquet``.

    Returns
    -------
    CampaignResults

    Raises
    ------
    bellerophon.errors.InputError
        The directory or its runs table is missing or unreadable; the table lacks ``run_id``,
        ``status``, ``periapsis_alt_km`` or a column the requirement bounds; it has no
        dispersed run; or a manifest field has the wrong type (:data:`MANIFEST_FIELDS`).
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise InputError(run_dir, "run_dir", "an existing bellerophon montecarlo output directory")
    runs_file = next((f for f in (run_dir / "runs.parquet", run_dir / "runs.csv") if f.is_file()), None)
    if runs_file is None:
        raise InputError(run_dir / "runs.parquet", "runs.parquet",
                         "a runs table (runs.parquet or runs.csv) written by bellerophon montecarlo")
    runs = _read_table(runs_file)
    manifest = _read_json(run_dir / "manifest.json")
    _check_manifest(manifest, run_dir / "manifest.json")
    n_stages = stage_count(runs.columns, manifest, run_dir / "manifest.json")
    for col in ("run_id", "status") + (("periapsis_alt_km",) if n_stages else ()):
        if col not in runs.columns:
            raise InputError(runs_file, col, "a column of the runs table")
    if not (runs["run_id"] != 0).any():
        raise InputError(runs_file, "run_id", "at least one dispersed run (run_id >= 1)")
    runs = runs.sort_values("run_id", kind="stable").reset_index(drop=True)
    runs["reason"] = runs["reason"].fillna("").astype(str) if "reason" in runs.columns else ""
    requirement, source = _requirement(manifest, _read_json(run_dir / "summary.json"), run_dir / "manifest.json",
                                       n_stages)
    runs["success"], runs["failure_mode"] = _judge(runs, requirement, runs_file)
    history_file = run_dir / "history.parquet"
    history = _read_table(history_file) if history_file.is_file() else None
    campaign = manifest.get("campaign") if isinstance(manifest.get("campaign"), dict) else {}
    campaign_file = str(manifest.get("campaign_file") or campaign.get("file") or "CAMPAIGN.toml")
    seed = manifest.get("seed", campaign.get("seed"))
    return CampaignResults(run_dir, runs, manifest, history, _inputs(manifest, runs, n_stages), requirement,
                           source, campaign_file, None if seed is None else int(seed), n_stages,
                           vehicle_margins(manifest) if MARGIN_LIMITS.keys() & set(runs.columns) else None)


MARGIN_LIMITS = {
    "min_phase_margin_deg": ("phase_margin_min_deg", "min", 1.0),
    "min_gain_margin_dB": ("gain_margin_min_dB", "min", 1.0),
    "max_gain_margin_low_dB": ("gain_margin_min_dB", "max", -1.0),
}
"""TVC-loop margin column (``montecarlo --margins``) -> (the vehicle's ``[margins]`` key, the side
its limit bounds, the sign it takes): the phase and upper gain margins at least the key's value,
the lower gain margin at most minus it (as ``bellerophon margins`` checks each slice)."""


def vehicle_margins(manifest):
    """The ``[margins]`` table of the vehicle file the manifest names ({} without one); None when
    that file cannot be read (moved, or no manifest)."""
    file = (manifest.get("vehicle") or {}).get("file") if isinstance(manifest.get("vehicle"), dict) else None
    if not file:
        return None
    try:
        return dict(load_vehicle(file).data.get("margins", {}))
    except (InputError, OSError):
        return None


def margin_limits(results):
    """{margin column: (side, bound, where the bound comes from)}: the campaign requirement's bound
    on the column when it has one, else the vehicle's ``[margins]`` limit (:data:`MARGIN_LIMITS`)."""
    req = results.requirement
    out = {}
    for col, (key, side, sign) in MARGIN_LIMITS.items():
        bounds = req.minimum if side == "min" else req.maximum
        if col in bounds:
            out[col] = (side, float(bounds[col]), "the campaign's requirement")
        elif key in (results.vehicle_margins or {}):
            out[col] = (side, sign * float(results.vehicle_margins[key]), f"the vehicle's [margins] {key}")
    return out


def rerun_command(results, run_id):
    """Shell command that re-flies one run alone, reproducing its row.

    Parameters
    ----------
    results : CampaignResults
    run_id : int

    Returns
    -------
    str
        ``bellerophon montecarlo --campaign FILE --runs ID [--seed S] --out RUN_DIR/rerun/runID``.
    """
    words = ["bellerophon", "montecarlo", "--campaign", results.campaign_file, "--runs", str(run_id)]
    if results.seed is not None:
        words += ["--seed", str(results.seed)]
    words += ["--out", str(results.run_dir / "rerun" / f"run{run_id}")]
    return shlex.join(words)
