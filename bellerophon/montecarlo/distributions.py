"""Distributions of the perturbation ``d`` of a dispersed vehicle key, one class each.

A draw turns one uniform ``u`` in (0, 1) into ``d`` by the distribution's inverse CDF, so that
every value is a pure function of its uniform (:mod:`bellerophon.montecarlo.sampling` keys the
uniforms by seed, run and path):

* ``normal``: ``d = sigma * z``, ``z`` the standard normal truncated at ``±clip_sigma``,
  ``z = ndtri(Phi(-c) + u (Phi(c) - Phi(-c)))`` (the same as ``scipy.stats.truncnorm.ppf``);
* ``uniform``: ``d = low + u (high - low)`` (``half_width = h`` means ``low = -h, high = h``);
* ``choice``: the value whose cell of the cumulative weights holds ``u`` (equal weights by default).

Each class reads and checks its own keys of a ``[[dispersion]]`` table (:meth:`from_table`) and
draws (:meth:`draw`); :data:`REGISTRY` maps the ``dist`` names to the classes, so a new
distribution is one more class here with the ``@register`` decorator. Dispersion practice (which
keys, which sigmas, truncation at 3 sigma) is docs/model.md §12.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy import special

from bellerophon.errors import InputError
from bellerophon.checks import number, require

#: dist name -> distribution class
REGISTRY = {}


def register(cls):
    """Class decorator: make ``cls`` available as ``dist = cls.name``."""
    REGISTRY[cls.name] = cls
    return cls


def where(i, table):
    """How dispersion ``i`` is named in errors: ``dispersion[3] (stage1.isp_vac_s)``."""
    return f"dispersion[{i}] ({table.get('path')})"


def parameter_keys():
    """Every parameter key of every registered distribution."""
    return set().union(*(cls.keys for cls in REGISTRY.values()))


@register
@dataclass(frozen=True)
class Normal:
    """Truncated normal: ``d = sigma * z``, ``|z| <= clip_sigma``.

    ``sigma`` is in the key's unit for ``mode = "add"``, a fraction of the nominal for ``scale``.
    """

    name: ClassVar[str] = "normal"
    keys: ClassVar[frozenset] = frozenset({"sigma", "clip_sigma"})
    sigma: float
    clip_sigma: float = 3.0

    @classmethod
    def from_table(cls, file, i, table):
        w = where(i, table)
        mode = table.get("mode", "add")
        if mode == "set":
            raise InputError(file, f"{w}.mode", "add or scale for dist = 'normal' (set needs uniform or choice)")
        sigma = float(number(file, f"{w}.sigma", require(file, table, "sigma", w + "."), minimum=0.0))
        clip = float(number(file, f"{w}.clip_sigma", table.get("clip_sigma", 3.0), minimum=0.0, strict=True,
                            allow_inf=True))
        if mode == "scale" and sigma * clip >= 1.0:
            raise InputError(file, f"{w}.sigma", "sigma * clip_sigma < 1 for mode = 'scale' "
                             "(sigma is a fraction of the nominal; the scale factor must stay positive)")
        return cls(sigma=sigma, clip_sigma=clip)

    def draw(self, u):
        u = np.asarray(u, dtype=float)
        c = self.clip_sigma
        lo = special.ndtr(-c)
        z = special.ndtri(lo + u * (special.ndtr(c) - lo))
        return self.sigma * np.clip(z, -c, c)

    def describe(self):
        how = f"normal, 1 sigma {self.sigma:g}"
        return how + ("" if math.isinf(self.clip_sigma) else f", truncated at {self.clip_sigma:g} sigma")


@register
@dataclass(frozen=True)
class Uniform:
    """Uniform on ``[low, high]``."""

    name: ClassVar[str] = "uniform"
    keys: ClassVar[frozenset] = frozenset({"low", "high", "half_width"})
    low: float
    high: float

    @classmethod
    def from_table(cls, file, i, table):
        w = where(i, table)
        if "half_width" in table:
            if "low" in table or "high" in table:
                raise InputError(file, f"{w}.half_width", "either half_width or low and high, not both")
            hw = float(number(file, f"{w}.half_width", table["half_width"], minimum=0.0))
            return cls(low=-hw, high=hw)
        low = float(number(file, f"{w}.low", require(file, table, "low", w + ".")))
        high = float(number(file, f"{w}.high", require(file, table, "high", w + ".")))
        if high < low:
            raise InputError(file, f"{w}.high", f"a number >= low = {low:g}, got {high:g}")
        return cls(low=low, high=high)

    def draw(self, u):
        u = np.asarray(u, dtype=float)
        return self.low + u * (self.high - self.low)

    def describe(self):
        return f"uniform on [{self.low:g}, {self.high:g}]"


@register
@dataclass(frozen=True)
class Choice:
    """One of ``values``, with probabilities proportional to ``weights`` (default equal)."""

    name: ClassVar[str] = "choice"
    keys: ClassVar[frozenset] = frozenset({"values", "weights"})
    values: tuple
    weights: tuple = ()

    @classmethod
    def from_table(cls, file, i, table):
        w = where(i, table)
        values = require(file, table, "values", w + ".")
        if not isinstance(values, list) or not values:
            raise InputError(file, f"{w}.values", "a non-empty list of numbers")
        values = tuple(float(number(file, f"{w}.values[{j}]", v)) for j, v in enumerate(values))
        weights = ()
        if "weights" in table:
            raw = table["weights"]
            if not isinstance(raw, list) or len(raw) != len(values):
                raise InputError(file, f"{w}.weights", f"a list of {len(values)} numbers >= 0 (one per value)")
            weights = tuple(float(number(file, f"{w}.weights[{j}]", x, minimum=0.0)) for j, x in enumerate(raw))
            if sum(weights) <= 0:
                raise InputError(file, f"{w}.weights", "weights with a positive sum")
        return cls(values=values, weights=weights)

    def draw(self, u):
        u = np.asarray(u, dtype=float)
        weights = np.asarray(self.weights if self.weights else np.ones(len(self.values)), dtype=float)
        cum = np.cumsum(weights) / weights.sum()
        idx = np.minimum(np.searchsorted(cum, u, side="right"), len(self.values) - 1)
        return np.asarray(self.values, dtype=float)[idx]

    def describe(self):
        how = "choice of " + ", ".join(f"{v:g}" for v in self.values)
        return how + (" (weights " + ", ".join(f"{x:g}" for x in self.weights) + ")" if self.weights else "")
