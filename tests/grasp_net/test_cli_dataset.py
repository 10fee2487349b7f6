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
