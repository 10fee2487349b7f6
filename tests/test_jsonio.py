"""rtg.jsonio: strict JSON (non-finite numbers as null), NumPy types, atomic writes."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from rtg.jsonio import atomic_path, dumps, to_strict, write_json


def _strict_loads(text: str):
    def refuse(name: str):
        raise ValueError(f"not JSON: {name}")

    return json.loads(text, parse_constant=refuse)


def test_non_finite_numbers_become_null_at_any_depth():
    obj = {"a": math.nan, "b": [1.0, math.inf, {"c": -math.inf, "d": (2, math.nan)}], "e": "NaN", "f": None}
    assert _strict_loads(dumps(obj)) == {"a": None, "b": [1.0, None, {"c": None, "d": [2, None]}], "e": "NaN",
                                         "f": None}


def test_numpy_scalars_and_arrays():
    obj = {"f32": np.float32(0.5), "nan64": np.float64("nan"), "i": np.int64(3), "b": np.bool_(True),
           "arr": np.array([[1.0, np.nan], [np.inf, 2.0]]), "iarr": np.arange(3, dtype=np.int16),
           np.int64(4): "key", "path": Path("a/b")}
    back = _strict_loads(dumps(obj))
    assert back == {"f32": 0.5, "nan64": None, "i": 3, "b": True, "arr": [[1.0, None], [None, 2.0]],
                    "iarr": [0, 1, 2], "4": "key", "path": "a/b"}
    assert isinstance(to_strict(np.float32(1.5)), float) and to_strict(np.nan) is None


def test_unserialisable_objects_are_refused():
    with pytest.raises(TypeError):
        dumps({"x": object()})


def test_write_json_is_strict_atomic_and_leaves_no_temp_file(tmp_path):
    path = tmp_path / "sub" / "out.json"
    write_json({"x": np.nan, "y": [np.float32(1.0)]}, path)
    assert _strict_loads(path.read_text()) == {"x": None, "y": [1.0]}
    with pytest.raises(TypeError):
        write_json({"x": object()}, path)
    assert _strict_loads(path.read_text()) == {"x": None, "y": [1.0]}  # the old file is kept
    assert [p.name for p in path.parent.iterdir()] == ["out.json"]
    write_json({"b": 1, "a": 2}, path, indent=None, sort_keys=True)
    assert path.read_text() == '{"a": 2, "b": 1}\n'


def test_atomic_path_names_are_unique_and_removed_on_error(tmp_path):
    target = tmp_path / "f.txt"
    with atomic_path(target) as a, atomic_path(target) as b:
        assert a != b and a.parent == b.parent == tmp_path
        a.write_text("1")
        b.write_text("2")
    assert target.read_text() == "1"  # the outer block finishes last
    with pytest.raises(RuntimeError), atomic_path(target) as c:
        c.write_text("3")
        raise RuntimeError("boom")
    assert target.read_text() == "1" and sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_complete_lines_drops_a_torn_last_line(tmp_path) -> None:
    from rtg.jsonio import complete_lines

    p = tmp_path / "log.jsonl"
    p.write_text('{"a": 1}\n{"b": 2}\n{"c": ')
    assert complete_lines(p, repair=False) == ['{"a": 1}', '{"b": 2}']
    assert p.read_text().endswith('{"c": ')  # a reader that does not write leaves the file alone
    assert complete_lines(p) == ['{"a": 1}', '{"b": 2}']
    assert p.read_text() == '{"a": 1}\n{"b": 2}\n'  # repaired: the next append starts a fresh line
    assert complete_lines(p) == ['{"a": 1}', '{"b": 2}']
    (tmp_path / "empty.jsonl").write_text("")
    assert complete_lines(tmp_path / "empty.jsonl") == []
