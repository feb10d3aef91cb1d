"""bellerophon: variable-mass quaternion 6DOF launch-vehicle and aircraft simulation with a TVC
autopilot and Monte Carlo dispersion campaigns that answer "how often, and how well, does it
reach orbit?".

The Python API (docs/api.md): :func:`load_vehicle`, :func:`run_flight`, :func:`run_nominal`,
:func:`load_campaign`, :func:`run_campaign` (with :class:`RunOptions`) and :func:`load_run_dir`;
figures come from the family modules of :mod:`bellerophon.figures`.
"""
import importlib

from .errors import InputError

__all__ = ["InputError", "FlightResult", "load_vehicle", "run_flight", "run_nominal", "load_campaign",
           "run_campaign", "RunOptions", "load_run_dir"]

_LAZY = {"FlightResult": "bellerophon.flight.simulate", "run_flight": "bellerophon.flight.simulate",
         "run_nominal": "bellerophon.flight.simulate", "load_vehicle": "bellerophon.vehicle",
         "load_campaign": "bellerophon.montecarlo.campaign", "run_campaign": "bellerophon.montecarlo.runner",
         "RunOptions": "bellerophon.montecarlo.runner", "load_run_dir": "bellerophon.report.reader"}
"""Public name -> the module that defines it, imported on first use."""


def __getattr__(name):
    """``__version__`` and the API, imported on first use: ``import bellerophon`` (every command
    starts with it, and every worker process) then loads neither numba nor pandas nor the package
    metadata until a command needs them."""
    if name == "__version__":
        from .version import package_version
        value = package_version()
    elif name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    else:
        raise AttributeError(f"module 'bellerophon' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    """The module's names with the lazy ones (tab completion in a notebook lists the API)."""
    return sorted([*globals(), *_LAZY, "__version__"])
