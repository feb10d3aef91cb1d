"""The output directory (``--out``): one campaign at a time, and earlier results kept until the
new ones are complete.

* Lock: a campaign holds the exclusive lock of ``OUT`` (:func:`bellerophon.rundir.locked`) from
  before it writes anything until it ends; a second command on the same directory is refused at
  once, naming the process that holds it.
* Staging: when ``OUT`` already holds results (any of :data:`OUTPUT_FILES` or chunks), a new run
  writes everything (chunks, manifest, tables) in a fresh ``OUT/.staging-NANOSECONDS/`` beside
  them, and only once it is complete are the earlier files replaced (:func:`finish`: moved aside,
  the new ones moved in with ``os.replace``, the old ones deleted). A run that fails or is
  interrupted leaves the earlier results as they were, and its own chunks in the staging
  directory, where ``--resume`` finds them (the newest staging directory is the run under way).
  In an empty ``OUT`` there is nothing to protect and the run writes in ``OUT`` itself.
"""
from __future__ import annotations

import os
import shutil
import time
from pathlib import Path

from bellerophon.montecarlo.chunks import CHUNK_DIR
from bellerophon.rundir import STAGING_PREFIX

OUTPUT_FILES = ("runs.parquet", "runs.csv", "history.parquet", "summary.json", "inputs.parquet",
                "errors.txt", "manifest.json")
"""What a campaign leaves in its directory (besides ``chunks/``); the manifest last."""


def stagings(out):
    """Staging directories in ``out``, oldest first."""
    found = [p for p in Path(out).glob(STAGING_PREFIX + "*") if p.is_dir()]
    return sorted(found, key=lambda p: int(p.name[len(STAGING_PREFIX):]) if p.name[len(STAGING_PREFIX):].isdigit() else -1)


def holds_results(out):
    out = Path(out)
    return any((out / f).exists() for f in OUTPUT_FILES) or any((out / CHUNK_DIR).glob("runs-*.parquet"))


def resume_dir(out):
    """The run under way in ``out``, for ``--resume``: the newest staging directory, else ``out``."""
    found = stagings(out)
    return found[-1] if found else Path(out)


def new_run_dir(out):
    """Where a new run writes: a fresh staging directory if ``out`` holds results, else ``out``."""
    out = Path(out)
    if not holds_results(out):
        return out
    path = out / f"{STAGING_PREFIX}{time.time_ns()}"
    path.mkdir()
    return path


def _listed(manifest_file):
    """The further files (beyond :data:`OUTPUT_FILES`) an earlier run's manifest lists in ``files``."""
    import json

    try:
        files = json.loads(Path(manifest_file).read_text()).get("files")
    except (OSError, ValueError, AttributeError):
        return []
    if not isinstance(files, list):
        return []
    return [f for f in files if isinstance(f, str) and f not in OUTPUT_FILES and f == Path(f).name
            and not f.startswith(".")]


def finish(out, run_dir, extra=()):
    """Put a complete run's files in place of the earlier ones; remove every staging directory.

    ``extra``: further file names the run wrote into ``run_dir`` (a sweep's figures), moved in
    with the tables; the further files the earlier run's manifest lists go with the earlier results,
    so no stale figure is left beside the new tables."""
    out, run_dir = Path(out), Path(run_dir)
    if run_dir != out:
        names = list(dict.fromkeys([CHUNK_DIR, *OUTPUT_FILES, *extra, *_listed(out / "manifest.json")]))
        trash = out / f".old-{time.time_ns()}"
        trash.mkdir()
        for name in names:
            if (out / name).exists():
                os.replace(out / name, trash / name)
        for name in names:
            if (run_dir / name).exists():
                os.replace(run_dir / name, out / name)
        shutil.rmtree(trash, ignore_errors=True)
    for stale in stagings(out):
        shutil.rmtree(stale, ignore_errors=True)
