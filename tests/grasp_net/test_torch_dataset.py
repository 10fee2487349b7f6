"""The streaming torch Dataset and its chunk-local sampler."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from torch.utils.data import DataLoader

from rtg.errors import ConfigError, DatasetFormatError
from rtg.grasp_net.dataset import GraspDatasetReader
from rtg.grasp_net.torch_dataset import ChunkShuffleSampler, GraspDataset, collate_batch


def test_items_match_the_file(small_h5: Path) -> None:
    ds = GraspDataset(small_h5, split="object_wise", subset="val")
    with GraspDatasetReader(small_h5) as r:
        _, val = r.split("object_wise")
        ims, hp, rfc = r.read("depth_ims_tf_table"), r.read("hand_poses"), r.read("robust_ferrari_canny")
        gs = r.read("grasp_success")
    val = np.sort(val)
    assert len(ds) == len(val)
    im, z, y = ds[3]
    assert im.shape == (1, 32, 32) and im.dtype == torch.float32
    assert z.shape == (1,) and z.dtype == torch.float32 and y.dtype == torch.int64 and y.shape == ()
    np.testing.assert_array_equal(im.numpy()[0], ims[val[3], :, :, 0])
    assert z.item() == pytest.approx(float(hp[val[3], 2]), abs=0)
    assert y.item() == int(rfc[val[3]] > 0.002)
    bi, bz, by = ds.__getitems__([5, 0, 5, 2])
    for j, i in enumerate([5, 0, 5, 2]):
        a, b, c = ds[i]
        assert torch.equal(bi[j], a) and torch.equal(bz[j], b) and torch.equal(by[j], c)
    np.testing.assert_array_equal(ds.labels(), (rfc[val] > 0.002).astype(np.uint8))
    succ = GraspDataset(small_h5, split=None, label_field="grasp_success")
    assert len(succ) == 300
    np.testing.assert_array_equal(succ.labels(), gs)


def test_loader_with_workers_reads_in_batches(small_h5: Path, monkeypatch) -> None:
    ds = GraspDataset(small_h5, split="image_wise", subset="train")
    sampler = ChunkShuffleSampler(ds, seed=1, window_chunks=2)
    seen = []
    orig = GraspDatasetReader.read

    def spy(self, field, index=None):
        out = orig(self, field, index)
        seen.append(len(out))
        return out

    monkeypatch.setattr(GraspDatasetReader, "read", spy)
    dl = DataLoader(ds, batch_size=16, sampler=sampler, collate_fn=collate_batch)
    labels = torch.cat([b[2] for b in dl])
    assert len(labels) == len(ds)
    assert max(seen) <= len(ds)  # the opening scan reads the 1-D label field, images only per batch
    image_reads = [n for n in seen if n <= 16]
    assert image_reads and max(image_reads) <= 16
    # two worker processes give the same batches as the main process
    dl2 = DataLoader(ds, batch_size=16, sampler=sampler, collate_fn=collate_batch, num_workers=2)
    for a, b in zip(DataLoader(ds, batch_size=16, sampler=sampler, collate_fn=collate_batch), dl2):
        for x, y in zip(a, b):
            assert torch.equal(x, y)


def test_chunk_shuffle_sampler_is_a_seeded_local_permutation(small_h5: Path) -> None:
    ds = GraspDataset(small_h5, split=None)
    s = ChunkShuffleSampler(ds, seed=4, window_chunks=1)
    o0, o1 = s.order(0), s.order(1)
    np.testing.assert_array_equal(np.sort(o0), np.arange(len(ds)))
    assert not np.array_equal(o0, o1)
    np.testing.assert_array_equal(o0, ChunkShuffleSampler(ds, seed=4, window_chunks=1).order(0))
    # with one-chunk windows, each chunk's rows are contiguous in the order
    chunks = ds.indices[o0] // ds.chunk_rows
    assert int(np.sum(np.diff(chunks) != 0)) == len(np.unique(chunks)) - 1


def test_bad_arguments(small_h5: Path, tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match="subset"):
        GraspDataset(small_h5, subset="test")
    with pytest.raises(DatasetFormatError, match="splits/nope"):
        GraspDataset(small_h5, split="nope")
    from rtg.grasp_net.dataset import GraspDatasetWriter
    from rtg.testing.datasets import K_TEST, synthetic_shard

    with GraspDatasetWriter(tmp_path / "n.h5", camera_intrinsics=K_TEST, gripper_width=0.08,
                            generator_config={}, seed=0) as w:
        s = synthetic_shard(np.random.default_rng(0), 10)
        s.pop("grasp_success")
        w.append_shard(s)
    with pytest.raises(DatasetFormatError, match="'grasp_success'.*missing"):
        GraspDataset(tmp_path / "n.h5", split=None, label_field="grasp_success")
