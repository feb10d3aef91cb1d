"""Output columns (flight/output.py): declared once, sourced from the named log row, converted once.

The history columns are the fields of :class:`bellerophon.core.log.LogRow` with their unit
suffix, in the same order (the compiled loop writes the row by field position, so a column out
of order would silently relabel numbers). ``to_output`` is the only place where values leave
SI; its conversions are checked here against the standard library's (``math.degrees``,
``numpy.degrees``: bit for bit) and the definitions 1 km = 1e3 m, 1 kN = 1e3 N.
"""
import math

import numpy as np
import pytest

from bellerophon.core.log import N_LOG, LogRow
from bellerophon.flight.output import HISTORY_COLUMNS, Column, summary_columns, to_output
from bellerophon.units import UNIT_TO_SI, si_name, unit_of


def test_history_columns_are_the_log_row_fields_in_order():
    assert [c.source for c in HISTORY_COLUMNS] == list(LogRow._fields)
    assert len(HISTORY_COLUMNS) == N_LOG == len(LogRow._fields)
    assert len({c.name for c in HISTORY_COLUMNS}) == len(HISTORY_COLUMNS)


@pytest.mark.parametrize("n_stages", [1, 3, 5])
def test_every_column_has_a_known_unit_suffix(n_stages):
    """Every column name ends in a unit suffix bellerophon.units knows (or is a registered
    unit-free name), and its declared unit is that suffix's: the description cannot say km
    while the value is in m. Summary names are unique and carry every stage's columns."""
    cols = summary_columns(n_stages)
    assert len({c.name for c in cols}) == len(cols)
    for k in range(1, n_stages + 1):
        assert {f"isp_stage{k}_s", f"burnout_mass_stage{k}_kg", f"burnout_time_stage{k}_s"} <= {c.name for c in cols}
    for c in (*cols, *HISTORY_COLUMNS):
        suffix = unit_of(c.name)
        assert suffix is not None, c.name
        if suffix:
            assert suffix in UNIT_TO_SI
            assert c.unit.replace("/", "_per_").replace(" ", "_").replace("^", "") == suffix, (c.name, c.unit)
        else:
            assert c.unit == "-", (c.name, c.unit)
        assert c.source == si_name(c.name) and c.description


def test_to_output_converts_exactly():
    """rad -> deg exactly as math.degrees (scalars) and numpy.degrees (arrays), rad/s -> deg/s
    likewise; m -> km by /1e3; SI units unchanged (the same object's value); text passes
    through untouched."""
    cols = (Column("inclination_deg", "deg", ""), Column("w_bi_b_x_deg_per_s", "deg/s", ""),
            Column("sma_km", "km", ""), Column("final_mass_kg", "kg", ""), Column("status", "-", ""),
            Column("reason", "-", ""), Column("thrust_kN", "kN", ""), Column("eccentricity", "-", ""))
    rng = np.random.default_rng(11)
    for value in [0.1, math.pi, -2.5e-7, 1.0 / 3.0, *rng.normal(scale=10.0, size=50)]:
        value = float(value)
        si = {"inclination": value, "w_bi_b_x": -value, "sma": 6.9e6 * value, "final_mass": value,
              "status": "orbit", "reason": "orbit 700.1 x 730.2 km", "thrust": 6300.0 * value,
              "eccentricity": abs(value)}
        out = to_output(cols, si)
        assert out["inclination_deg"] == math.degrees(value)
        assert out["w_bi_b_x_deg_per_s"] == math.degrees(-value)
        assert out["sma_km"] == si["sma"] / 1e3
        assert out["thrust_kN"] == si["thrust"] / 1e3
        assert out["final_mass_kg"] == value and out["eccentricity"] == abs(value)
        assert out["status"] == "orbit" and out["reason"] == "orbit 700.1 x 730.2 km"
    arr = rng.normal(size=1000)
    out = to_output(HISTORY_COLUMNS, {f: arr * (i + 1) for i, f in enumerate(LogRow._fields)})
    for i, c in enumerate(HISTORY_COLUMNS):
        si = arr * (i + 1)
        if c.unit in ("deg", "deg/s"):
            np.testing.assert_array_equal(out[c.name], np.degrees(si))
        else:
            np.testing.assert_array_equal(out[c.name], si)
    assert list(out) == [c.name for c in HISTORY_COLUMNS]


def test_to_output_names_the_missing_source():
    with pytest.raises(KeyError, match="'alt'"):
        to_output((Column("alt_km", "km", ""),), {"altitude": 1.0})
