"""Named records (phast.arith.records): one field list, a numpy row and a Python object alike."""

from __future__ import annotations

import math

import numpy as np
import pytest

from phast.arith.records import F8, I8, RecordError, RecordType, field, merged

ARM = RecordType("Arm", [field("ee", F8, 7, default=0.0), field("steps", I8),
                         field("best", default=math.inf)])
EXTRA = RecordType("Extra", [field("steps", I8), field("grid", F8, (2, 3))])


def test_a_python_record_starts_at_the_defaults_and_keeps_lists_apart():
    a, b = ARM.new(), ARM.new(steps=3)
    assert a.ee == [0.0] * 7 and a.steps == 0 and a.best == math.inf and b.steps == 3
    a.ee[0] = 1.0
    assert b.ee[0] == 0.0  # every record owns its lists
    with pytest.raises(AttributeError):
        a.nope = 1  # slots: a misspelt field is an error, not a new attribute
    with pytest.raises(RecordError, match="no field 'nope'"):
        ARM.new(nope=1)


def test_rows_start_at_the_defaults_and_copy_both_ways():
    rows = ARM.zeros(2)
    assert rows["best"].tolist() == [math.inf, math.inf] and rows.dtype.isalignedstruct
    rec = ARM.new(steps=4)
    rec.ee[6] = 0.5
    ARM.put(rec, rows[1])
    assert rows[1]["steps"] == 4 and rows[1]["ee"][6] == 0.5
    back = ARM.new()
    ARM.take(rows[1], back)
    assert back.ee == rec.ee and back.steps == 4 and type(back.steps) is int
    assert type(back.ee[0]) is float


def test_merged_records_hold_each_field_once_and_refuse_a_conflict():
    both = merged("Both", ARM, EXTRA)
    assert both.names == ("ee", "steps", "best", "grid")
    row = both.zeros(1)[0]
    rec = EXTRA.new(steps=2)
    rec.grid[1][2] = 7.0
    EXTRA.put(rec, row)
    assert row["grid"][1, 2] == 7.0 and row["steps"] == 2
    with pytest.raises(RecordError, match="field 'steps' is i8"):
        merged("Bad", ARM, [field("steps", F8)])
    with pytest.raises(RecordError, match="given twice"):
        RecordType("Twice", [field("a"), field("a")])


def test_a_copy_is_deep_and_as_dict_is_plain_data():
    rec = EXTRA.new()
    twin = rec.copy()
    twin.grid[0][0] = 1.0
    assert rec.grid[0][0] == 0.0
    assert rec.as_dict() == {"steps": 0, "grid": [[0.0] * 3, [0.0] * 3]}
    assert np.zeros(1, EXTRA.dtype)["grid"].shape == (1, 2, 3)
