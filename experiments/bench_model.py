"""Latency of the keypoint diffusion model on CPU: forward, DDIM/DDPM sampling, training throughput.

Prints Markdown tables. "forward" is one denoising evaluation (condition incl. the PointNet
embedding, plus one U-Net call), "U-Net traced as it is" the same through a TorchScript trace of
the U-Net module, "traced forward" through the planners' path (``DiffusionSettings.traced``: the
trace of the U-Net's CPU re-layout, :mod:`nicol_drake.learning.fast_unet`; traced before timing);
the sampling columns time a whole (eager) ``model.sample`` call.
Weights are random: latency does not depend on them. As in planning, a batch shares one scene:
its cloud (4,096 points) is encoded once per call and the embedding broadcast.

    python experiments/bench_model.py                                  # the full grid (minutes)
    python experiments/bench_model.py --batches 32 --samplers ddim10   # quick
"""

from __future__ import annotations

import argparse
import time
import warnings

import torch
from common import md_header, md_row, median_seconds, pin_threads

from nicol_drake.learning.config import ModelConfig
from nicol_drake.learning.model import KeypointDiffusionModel
from nicol_drake.robot import ARM_LOWER, ARM_UPPER

SAMPLERS = {"ddim10": ("ddim", 10), "ddpm100": ("ddpm", 100)}


def _inputs(batch: int, num_points: int, use_point_cloud: bool, generator: torch.Generator):
    lower = torch.tensor(ARM_LOWER, dtype=torch.float32)
    upper = torch.tensor(ARM_UPPER, dtype=torch.float32)
    start = lower + (upper - lower) * torch.rand(batch, 8, generator=generator)
    goal = lower + (upper - lower) * torch.rand(batch, 8, generator=generator)
    # one scene for the whole batch, as in planning: the cloud is encoded once and broadcast
    cloud = torch.rand(1, num_points, 3, generator=generator) if use_point_cloud else None
    return start, goal, cloud


def bench_inference(config: ModelConfig, batch: int, samplers: list[str], repeats: int) -> dict:
    torch.manual_seed(0)
    model = KeypointDiffusionModel(config).eval()
    generator = torch.Generator().manual_seed(0)
    start, goal, cloud = _inputs(batch, config.num_points, config.use_point_cloud, generator)
    x = torch.randn(batch, config.horizon, config.action_dim, generator=generator)
    t = torch.full((batch,), config.num_train_timesteps - 1, dtype=torch.long)

    @torch.no_grad()
    def forward():
        model.unet(x, t, model.global_condition(start, goal, cloud))

    @torch.no_grad()
    def forward_traced():
        cond = model.global_condition(start, goal, cloud)
        model._denoiser(True, x, cond)(x, t, cond)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        plain = torch.jit.trace(model.unet, (x, t, model.global_condition(start, goal, cloud)), check_trace=False)

    @torch.no_grad()
    def forward_plain():
        cond = model.global_condition(start, goal, cloud)
        plain(x, t, cond)

    row = {"forward": median_seconds(forward, repeats), "plain": median_seconds(forward_plain, repeats),
           "traced": median_seconds(forward_traced, repeats)}
    for name in samplers:
        sampler, steps = SAMPLERS[name]
        row[name] = median_seconds(
            lambda: model.sample(start, goal, cloud, sampler=sampler, steps=steps, generator=generator),
            max(1, repeats // 3) if steps > 20 else repeats)
    return row


def bench_training(config: ModelConfig, batch: int, steps: int) -> float:
    """Training samples per second (AdamW step on the denoising loss)."""
    torch.manual_seed(0)
    model = KeypointDiffusionModel(config).train()
    optimizer = torch.optim.AdamW([p for p in model.parameters() if p.requires_grad], lr=1e-4)
    generator = torch.Generator().manual_seed(0)
    start, goal, cloud = _inputs(batch, config.num_points, config.use_point_cloud, generator)
    target = torch.rand(batch, config.horizon, config.action_dim, generator=generator)

    def step():
        loss = model.compute_loss(start, goal, target, cloud, generator=generator)
        optimizer.zero_grad(set_to_none=True)
        loss.backward()
        optimizer.step()

    step()  # warm-up
    begin = time.perf_counter()
    for _ in range(steps):
        step()
    return batch * steps / (time.perf_counter() - begin)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--down-dims", nargs="+", default=["32,64,128", "64,128,256"],
                        help="U-Net widths, comma-separated per size")
    parser.add_argument("--batches", nargs="+", type=int, default=[1, 16, 32, 64])
    parser.add_argument("--samplers", nargs="+", choices=sorted(SAMPLERS), default=["ddim10", "ddpm100"])
    parser.add_argument("--point-cloud", choices=["both", "off", "on"], default="both")
    parser.add_argument("--num-points", type=int, default=4096)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--train-batch", type=int, default=64)
    parser.add_argument("--train-steps", type=int, default=5, help="0 skips the training benchmark")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args(argv)
    pin_threads(args.threads)

    sizes = [tuple(int(v) for v in text.split(",")) for text in args.down_dims]
    clouds = {"both": [False, True], "off": [False], "on": [True]}[args.point_cloud]
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads, CPU, {args.num_points} points, "
          f"median of {args.repeats}\n")
    header = ["down_dims", "point cloud", "batch", "forward (ms)", "U-Net traced as it is (ms)",
              "traced forward (ms)", "eager / traced"] + \
        [f"{s} (ms)" for s in args.samplers]
    print(md_header(header, "l" * len(header)))
    for dims in sizes:
        for use_cloud in clouds:
            config = ModelConfig(down_dims=dims, use_point_cloud=use_cloud, num_points=args.num_points)
            for batch in args.batches:
                row = bench_inference(config, batch, args.samplers, args.repeats)
                cells = [str(dims), "yes" if use_cloud else "no", str(batch)]
                cells += [f"{1000 * row[k]:.1f}" for k in ["forward", "plain", "traced"]]
                cells += [f"{row['forward'] / row['traced']:.2f}"] + [f"{1000 * row[k]:.1f}" for k in args.samplers]
                print(md_row(cells), flush=True)
    if args.train_steps > 0:
        print(f"\n| down_dims | point cloud | training samples/s (batch {args.train_batch}) |\n|---|---|---|")
        for dims in sizes:
            for use_cloud in clouds:
                config = ModelConfig(down_dims=dims, use_point_cloud=use_cloud, num_points=args.num_points)
                rate = bench_training(config, args.train_batch, args.train_steps)
                print(f"| {dims} | {'yes' if use_cloud else 'no'} | {rate:.0f} |", flush=True)


if __name__ == "__main__":
    main()
