"""Discovery on nine real RealSense frames (research-only data, never copied into the repository).

The frames live beside the repository at ``../shared/real/tabletop-realsense`` (or where ``RTG_REAL_FRAMES``
points); without them these tests skip. Each frame must give an answer without an exception, with the
supporting table found, and the number of objects found on it must lie within max(1, 20 %) of the count by
eye (the folder's README) in at least 7 of the 9 frames.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from rtg.bench.detect import run_real_frames

_ROOT = Path(__file__).resolve().parents[2]
_FOLDER = Path(os.environ.get("RTG_REAL_FRAMES") or _ROOT.parent / "shared" / "real" / "tabletop-realsense")

pytestmark = pytest.mark.skipif(
    not (_FOLDER / "camera_params.json").exists(),
    reason=f"the real frames (research-only licence, not in the repository) are absent: {_FOLDER}",
)


@pytest.fixture(scope="module")
def report():
    return run_real_frames(str(_FOLDER))


def test_no_exception_and_a_table_on_every_frame(report):
    assert report["n_frames"] == 9
    for f in report["frames"]:
        assert f["error"] is None, f
        assert f["table_found"], f


def test_object_count_within_tolerance_on_seven_of_nine(report):
    rows = [(f["frame"], f["found"], f["by_eye"]) for f in report["frames"]]
    assert report["within"] >= 7, rows


def test_bench_detect_real_option(tmp_path, capsys):
    import argparse
    import json

    from rtg._cli import bench_detect

    parser = argparse.ArgumentParser()
    bench_detect.add_arguments(parser)
    args = parser.parse_args(["--real", str(_FOLDER), "--json", str(tmp_path / "real.json")])
    assert bench_detect.run(args) == 0
    doc = json.loads((tmp_path / "real.json").read_text())
    assert doc["n_frames"] == 9 and doc["errors"] == 0
    assert "within max(1, 20 %)" in capsys.readouterr().out
