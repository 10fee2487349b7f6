"""The dataset subcommands through the real ``rtg`` entry point."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from rtg.cli import main
from rtg.grasp_net.dataset import GraspDatasetReader


def test_check_export_import_cli(small_h5: Path, tmp_path: Path, capsys) -> None:
    assert main(["dataset", "check", str(small_h5), "--json", str(tmp_path / "c.json")]) == 0
    rep = json.loads((tmp_path / "c.json").read_text())
    assert rep["num_rows"] == 300 and "object_wise" in rep["splits"]
    assert main(["dataset", "export-dexnet", str(small_h5), "--out", str(tmp_path / "dx")]) == 0
    assert main(["dataset", "import-dexnet", str(tmp_path / "dx"), "--out", str(tmp_path / "b.h5")]) == 0
    with GraspDatasetReader(small_h5) as a, GraspDatasetReader(tmp_path / "b.h5") as b:
        np.testing.assert_array_equal(a.read("depth_ims_tf_table"), b.read("depth_ims_tf_table"))
    # a bad input is a clear one-line error with exit status 1
    (tmp_path / "bad.h5").write_bytes(b"nope")
    capsys.readouterr()
    assert main(["dataset", "check", str(tmp_path / "bad.h5")]) == 1
    assert "bad.h5" in capsys.readouterr().err


def test_existing_output_names_the_command_line_flags(small_h5: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "taken.h5"
    out.write_bytes(b"x")
    assert main(["dataset", "generate", "--out", str(out), "--split", "primitives", "--objects", "1", "--poses", "1",
                 "--grasps-per-image", "2", "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "--resume" in err and "--overwrite" in err
    (tmp_path / "dx").mkdir()
    (tmp_path / "dx" / "f").write_text("x")
    assert main(["dataset", "export-dexnet", str(small_h5), "--out", str(tmp_path / "dx")]) == 1
    assert "--overwrite" in capsys.readouterr().err
