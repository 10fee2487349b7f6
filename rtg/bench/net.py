"""GQ-CNN speed against the machine's own limit: the FLOP/s a large plain conv2d reaches in the same run.

Figures (all measured in one process, best of ``repeats`` timings, after a warm-up):

* ``conv_limit_gflops``: a 5×5, 64→64-channel conv on a (batch, 64, 32, 32) input (gqcnn-2.0's dominant
  layer shape, 2·B·64·64·25·32² FLOPs), the most this CPU does with PyTorch.
* per model: ``flops_per_grasp`` (conv + fc multiply-adds × 2), inference ``grasps_per_s`` and its
  ``inference_gflops`` / ``inference_ratio`` to the limit; training ``samples_per_s`` (forward, backward,
  SGD step at ``train_batch``; counted as 3× forward FLOPs) and ``train_ratio``.
* ``lrn``: fast LRN vs ``torch.nn.functional.local_response_norm`` on a (batch, 64, 32, 32) activation,
  forward and forward+backward, ``speedup`` = torch time / fast time.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import torch
import torch.nn.functional as F

from rtg.errors import ConfigError
from rtg.grasp_net.models import ARCHITECTURES, FastLRN, build_model, model_flops
from rtg.grasp_net.train import TrainConfig

__all__ = ["bench_net"]


def _best(fn: Callable[[], object], repeats: int) -> float:
    fn()
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def bench_net(
    *,
    archs: Sequence[str] = ("gqcnn-2.0", "gqcnn-cpu"),
    threads: int = 2,
    infer_batch: int = 256,
    train_batch: int = TrainConfig.batch_size,
    train_steps: int = 5,
    repeats: int = 5,
    seed: int = 0,
) -> dict[str, Any]:
    """Measure; see the module docstring for the keys.

    Args:
        archs: registered architecture names (:data:`rtg.grasp_net.models.ARCHITECTURES`).
        threads: ``torch.set_num_threads`` for the run (restored afterwards).
        infer_batch: grasps per inference call.
        train_batch: samples per SGD step (the training recipe's, :attr:`TrainConfig.batch_size`).
        train_steps: SGD steps per timing.
        repeats: timings per figure (the best is kept).
        seed: torch seed for weights and inputs.

    Returns:
        JSON-serialisable dict.
    """
    for a in archs:
        if a not in ARCHITECTURES:
            raise ConfigError(f"archs: expected names in {', '.join(ARCHITECTURES)}, found {a!r}")
    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        torch.manual_seed(seed)
        out: dict[str, Any] = {"threads": threads, "torch": torch.__version__, "infer_batch": infer_batch,
                               "train_batch": train_batch}
        b = 64
        x = torch.randn(b, 64, 32, 32)
        conv = torch.nn.Conv2d(64, 64, 5, padding=2)
        with torch.inference_mode():
            t = _best(lambda: conv(x), repeats)
        limit = 2 * b * 64 * 64 * 25 * 32 * 32 / t / 1e9
        out["conv_limit_gflops"] = limit
        models: dict[str, Any] = {}
        for name in archs:
            torch.manual_seed(seed)
            m = build_model(name)
            flops = model_flops(m)
            m.eval()
            im, z = torch.randn(infer_batch, 1, 32, 32), torch.randn(infer_batch, 1)
            with torch.inference_mode():
                ti = _best(lambda m=m, im=im, z=z: m(im, z), repeats)
            gps = infer_batch / ti
            m.train()
            opt = torch.optim.SGD(m.parameters(), lr=1e-3, momentum=0.9)
            tim, tz = torch.randn(train_batch, 1, 32, 32), torch.randn(train_batch, 1)
            ty = torch.randint(0, 2, (train_batch,))

            def steps(m=m, opt=opt, tim=tim, tz=tz, ty=ty) -> None:
                for _ in range(train_steps):
                    loss = F.cross_entropy(m(tim, tz), ty)
                    opt.zero_grad(set_to_none=True)
                    loss.backward()
                    opt.step()

            tt = _best(steps, max(2, repeats // 2))
            sps = train_batch * train_steps / tt
            models[name] = {
                "params": sum(p.numel() for p in m.parameters()),
                "flops_per_grasp": flops,
                "grasps_per_s": gps,
                "inference_gflops": flops * gps / 1e9,
                "inference_ratio": flops * gps / 1e9 / limit,
                "samples_per_s": sps,
                "train_gflops": 3 * flops * sps / 1e9,
                "train_ratio": 3 * flops * sps / 1e9 / limit,
            }
        out["models"] = models
        a = torch.randn(b, 64, 32, 32).relu_() * 10
        fast = FastLRN()
        with torch.inference_mode():
            t_fast = _best(lambda: fast(a), repeats)
            t_torch = _best(lambda: F.local_response_norm(a, 5, alpha=2e-5 * 5, beta=0.75, k=1.0), repeats)
        ag = a.clone().requires_grad_()

        def fb(fn: Callable[[torch.Tensor], torch.Tensor]) -> None:
            fn(ag).sum().backward()

        t_fast_b = _best(lambda: fb(fast), repeats)
        t_torch_b = _best(lambda: fb(lambda v: F.local_response_norm(v, 5, alpha=1e-4, beta=0.75, k=1.0)), repeats)
        with torch.inference_mode():
            t_conv = _best(lambda: conv(a), repeats)
        out["lrn"] = {
            "shape": [b, 64, 32, 32],
            "fast_forward_s": t_fast,
            "torch_forward_s": t_torch,
            "speedup_forward": t_torch / t_fast,
            "fast_fwd_bwd_s": t_fast_b,
            "torch_fwd_bwd_s": t_torch_b,
            "speedup_fwd_bwd": t_torch_b / t_fast_b,
            "conv5x5_forward_s": t_conv,
            "fast_over_conv": t_fast / t_conv,
            "torch_over_conv": t_torch / t_conv,
        }
        return out
    finally:
        torch.set_num_threads(old)
