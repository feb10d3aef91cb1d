"""Checks of TOML values shared by the campaign table, the dispersions and the requirement.

Each failed check is one :class:`~bellerophon.errors.InputError` naming the file, the dotted key
and what was expected, so that a bad campaign stops before anything runs.
"""
from __future__ import annotations

import difflib
import math

from bellerophon.errors import InputError


def is_number(v):
    """An int or a float, not a bool."""
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def unknown(file, where, table, allowed):
    """Refuse a key of ``table`` not in ``allowed`` (with the nearest allowed key as a hint)."""
    for key in table:
        if key not in allowed:
            near = difflib.get_close_matches(key, sorted(allowed), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else ""
            raise InputError(file, f"{where}{key}", "an unknown key" + hint + "; allowed: " + ", ".join(sorted(allowed)))


def number(file, key, value, *, minimum=None, strict=False, integer=False, allow_inf=False):
    """``value`` if it is a finite number (or an integer), ``>= minimum`` (``>`` when strict)."""
    if integer:
        ok = isinstance(value, int) and not isinstance(value, bool)
        what = "an integer"
    else:
        ok = is_number(value) and (math.isfinite(value) or (allow_inf and value == math.inf))
        what = "a finite number" if not allow_inf else "a number (inf allowed)"
    if minimum is not None:
        if ok:
            ok = value > minimum if strict else value >= minimum
        what += f" {'>' if strict else '>='} {minimum:g}"
    if not ok:
        raise InputError(file, key, f"{what}, got {value!r}")
    return value


def require(file, table, key, where):
    """``table[key]``, or an InputError naming the missing key."""
    if key not in table:
        raise InputError(file, f"{where}{key}", "a required key that is missing")
    return table[key]
