"""The shipped student's network three ways on one thread: eager, the TorchScript trace of its CPU
re-layout (what the planners run), and that re-layout in ONNX Runtime.

Needs ``pip install onnxruntime onnx`` (not a dependency of the project: docs/decisions.md says
why). Prints the median time of one evaluation per batch size and the largest difference from
the trace.

    python experiments/bench_onnx.py --batches 8 32      # ~1 min
"""

from __future__ import annotations

import argparse
import io
import os
import sys
import warnings

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import median_seconds  # noqa: E402


def median_ms(f, n: int) -> float:
    return 1e3 * median_seconds(f, n, warmup=10)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--checkpoint", default="keypoints_line_1step")
    ap.add_argument("--batches", type=int, nargs="+", default=[8, 32])
    ap.add_argument("--repeats", type=int, default=200)
    args = ap.parse_args(argv)
    try:
        import onnxruntime as ort
    except ImportError:
        print("needs onnxruntime: pip install onnxruntime onnx", file=sys.stderr)
        return 2
    import torch

    from nicol_drake.learning.checkpoint import load_checkpoint
    from nicol_drake.learning.fast_unet import FastUnet1D

    torch.set_num_threads(1)
    model = load_checkpoint(args.checkpoint).eval()
    horizon = model.config.horizon
    cond_dim = model.unet.global_cond_dim if hasattr(model.unet, "global_cond_dim") else None
    if cond_dim is None:  # the first FiLM layer's input width
        cond_dim = next(m for m in model.unet.modules() if isinstance(m, torch.nn.Linear)).in_features
    fast = FastUnet1D(model.unet, horizon).eval()
    print(f"{args.checkpoint}: inputs (B, {horizon}, 8), condition {cond_dim}; onnxruntime {ort.__version__}, "
          f"torch {torch.__version__}, one thread")
    for batch in args.batches:
        x = torch.randn(batch, horizon, 8)
        t = torch.zeros(batch, dtype=torch.long)
        cond = torch.randn(batch, cond_dim)
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            trace = torch.jit.trace(fast, (x, t, cond), check_trace=False)
            ref = trace(x, t, cond).numpy()
            buf = io.BytesIO()
            torch.onnx.export(fast, (x, t, cond), buf, input_names=["x", "t", "cond"], output_names=["y"],
                              dynamic_axes={k: {0: "batch"} for k in ("x", "t", "cond", "y")}, opset_version=17,
                              dynamo=False)
            options = ort.SessionOptions()
            options.intra_op_num_threads = options.inter_op_num_threads = 1
            session = ort.InferenceSession(buf.getvalue(), options, providers=["CPUExecutionProvider"])
            feeds = {"x": x.numpy(), "t": t.numpy(), "cond": cond.numpy()}
            diff = float(np.abs(session.run(None, feeds)[0] - ref).max())
            eager = median_ms(lambda: model.unet(x, t, cond), args.repeats)
            traced = median_ms(lambda: trace(x, t, cond), args.repeats)
            onnx = median_ms(lambda: session.run(None, feeds), args.repeats)
        print(f"batch {batch}: eager {eager:.2f} ms, trace {traced:.2f} ms, ONNX Runtime {onnx:.2f} ms "
              f"({traced / onnx:.2f}x the trace; largest difference {diff:.1e})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
