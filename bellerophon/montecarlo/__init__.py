"""Monte Carlo dispersion campaigns: draw every run's inputs, fly them in parallel, keep each
finished chunk on disk, assemble the runs table and its statistics.

Modules, one concern each: :mod:`.campaign` (campaign files), :mod:`.distributions` (one class per
``dist``), :mod:`.sampling` (keyed draws),
:mod:`.runset` (run ids as ranges), :mod:`.runner` (draw -> fly -> land -> assemble),
:mod:`.worker` (flying one chunk), :mod:`.crash` (workers that die), :mod:`.chunks` (chunk files
and assembly), :mod:`.manifest` (manifest.json, resume checks), :mod:`.outdir` (lock, staging),
:mod:`.backends` (in-process, loky, Dask). What a run's results mean (the requirement, the
statistics) is in :mod:`bellerophon.results`; the commands are in :mod:`bellerophon.commands`.
"""
import importlib

__all__ = ["RunOptions", "RunSet", "load_campaign", "parse_runs", "resolve_campaign", "run_campaign"]

_HOME = {"load_campaign": "campaign", "resolve_campaign": "campaign", "RunOptions": "runner", "run_campaign": "runner",
         "RunSet": "runset", "parse_runs": "runset"}


def __getattr__(name):
    """The package API, imported on first use (``import bellerophon.montecarlo`` loads nothing
    else)."""
    if name not in _HOME:
        raise AttributeError(f"module 'bellerophon.montecarlo' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"bellerophon.montecarlo.{_HOME[name]}"), name)
    globals()[name] = value
    return value
