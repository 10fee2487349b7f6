"""``bench_net`` returns consistent figures (no timing assertions)."""

from __future__ import annotations

import pytest

from rtg.bench.net import bench_net
from rtg.errors import ConfigError
from rtg.grasp_net.models import build_model, model_flops


def test_bench_net_keys_and_consistency() -> None:
    r = bench_net(archs=("gqcnn-cpu",), threads=1, infer_batch=8, train_batch=8, train_steps=1, repeats=1)
    m = r["models"]["gqcnn-cpu"]
    assert m["flops_per_grasp"] == model_flops(build_model("gqcnn-cpu"))
    assert m["inference_gflops"] == pytest.approx(m["flops_per_grasp"] * m["grasps_per_s"] / 1e9)
    assert m["inference_ratio"] == pytest.approx(m["inference_gflops"] / r["conv_limit_gflops"])
    train_gflops = 3 * m["flops_per_grasp"] * m["samples_per_s"] / 1e9
    assert m["train_ratio"] == pytest.approx(train_gflops / r["conv_limit_gflops"])
    assert r["lrn"]["speedup_forward"] == pytest.approx(r["lrn"]["torch_forward_s"] / r["lrn"]["fast_forward_s"])
    with pytest.raises(ConfigError, match="archs"):
        bench_net(archs=("nope",))
