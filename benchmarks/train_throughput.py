"""Training and inference throughput of the synthesis module at 256 and 512 px.

For each device (CPU; CUDA when available), precision mode and tile size it
times, with the networks of a profile (default ``configs/paper.yaml``, its
widths and block counts, tile size replaced):

- **train step**: one full cGAN step as training runs it
  (:func:`streetlib.train.cgan_step`: frozen encoder forward, G forward, one D
  step on [real; fake], one G step), images/s = batch / step time;
- **inference**: encoder + G with test-time dropout 0.95 in all dropout blocks
  (what :func:`streetlib.synthesize.synthesize` runs), images/s;
- **peak memory**: CUDA ``max_memory_allocated``; on CPU the peak RSS of the
  worker process that ran the row (each row runs in a fresh process).

CUDA modes: fp32, bf16 autocast, and each with channels_last. CPU: fp32 only
(bf16 autocast on CPU is slower than fp32 on most x86 CPUs without AMX).

Usage::

    .venv/bin/python benchmarks/train_throughput.py                  # CPU, plus CUDA if present
    .venv/bin/python benchmarks/train_throughput.py --device cuda --batch 8 --repeats 10
    .venv/bin/python benchmarks/train_throughput.py --threads 2 --batch-cpu 1 --out runs/throughput.json
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import platform
import resource
import sys
import time
from contextlib import nullcontext
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

MODES_CUDA = (("fp32", False, False), ("fp32+channels_last", False, True), ("bf16", True, False),
              ("bf16+channels_last", True, True))


def run_row(spec: dict) -> dict:
    """One (device, mode, size) row, in its own process."""
    import torch

    from streetlib.nn import define_networks
    from streetlib.profile import load_profile
    from streetlib.train import cgan_step, freeze

    torch.set_num_threads(spec["threads"])
    torch.manual_seed(0)
    device = torch.device(spec["device"])
    profile = load_profile(spec["profile"]).replace(tile_size_px=spec["size"])
    nets = define_networks(profile)
    fmt = torch.channels_last if spec["channels_last"] else torch.contiguous_format
    encoder = freeze(nets["autoencoder"].encoder).to(device=device, memory_format=fmt)
    g = nets["generator"].to(device=device, memory_format=fmt).train()
    d = nets["discriminator"].to(device=device, memory_format=fmt).train()
    opt_g = torch.optim.Adam(g.parameters(), lr=2e-4, betas=(0.5, 0.999))
    opt_d = torch.optim.Adam(d.parameters(), lr=2e-4, betas=(0.5, 0.999))
    b, s = spec["batch"], spec["size"]
    cond = torch.rand(b, profile.encoding.channels, s, s, device=device).contiguous(memory_format=fmt)
    real = (torch.rand(b, 1, s, s, device=device) > 0.85).float().mul(2).sub(1).contiguous(memory_format=fmt)

    def autocast():
        return torch.autocast("cuda", dtype=torch.bfloat16) if spec["bf16"] else nullcontext()

    def sync():
        if device.type == "cuda":
            torch.cuda.synchronize()

    def timed(fn, repeats):
        fn()  # warm-up (cuDNN autotuning, allocator)
        sync()
        times = []
        for _ in range(repeats):
            start = time.perf_counter()
            fn()
            sync()
            times.append(time.perf_counter() - start)
        times.sort()
        return times[len(times) // 2]

    if device.type == "cuda":
        torch.backends.cudnn.benchmark = True
        torch.cuda.reset_peak_memory_stats()
    step_s = timed(lambda: cgan_step(encoder, g, d, opt_g, opt_d, cond, real, autocast=autocast), spec["repeats"])
    train_peak = torch.cuda.max_memory_allocated() if device.type == "cuda" else None

    rng = torch.Generator(device=device).manual_seed(0)

    def infer():
        with torch.no_grad(), autocast(), g.sampling(0.95, "all", rng):
            g(encoder(cond))

    if device.type == "cuda":
        torch.cuda.reset_peak_memory_stats()
    infer_s = timed(infer, spec["repeats"])
    infer_peak = torch.cuda.max_memory_allocated() if device.type == "cuda" else None
    rss_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {
        **spec,
        "train_step_s": step_s,
        "train_img_s": b / step_s,
        "infer_s": infer_s,
        "infer_img_s": b / infer_s,
        "train_peak_mib": train_peak / 2**20 if train_peak is not None else rss_mib,
        "infer_peak_mib": infer_peak / 2**20 if infer_peak is not None else rss_mib,
        "memory": "cuda max_memory_allocated" if device.type == "cuda" else "process peak RSS (train + infer)",
        "card": torch.cuda.get_device_name(device) if device.type == "cuda" else platform.processor() or platform.machine(),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--profile", default=str(ROOT / "configs" / "paper.yaml"))
    parser.add_argument("--sizes", type=int, nargs="+", default=[256, 512])
    parser.add_argument("--device", choices=["auto", "cpu", "cuda"], default="auto",
                        help="auto: CPU rows, plus CUDA rows when CUDA is available")
    parser.add_argument("--batch-cpu", type=int, default=1)
    parser.add_argument("--batch", type=int, default=8, help="CUDA batch size")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2, help="torch CPU threads")
    parser.add_argument("--out", help="write the rows as JSON here")
    args = parser.parse_args(argv)

    import torch

    cuda = torch.cuda.is_available()
    specs = []
    base = dict(profile=args.profile, repeats=args.repeats, threads=args.threads)
    if args.device in ("auto", "cpu"):
        specs += [dict(base, device="cpu", mode="fp32", bf16=False, channels_last=False, size=s, batch=args.batch_cpu)
                  for s in args.sizes]
    if args.device == "cuda" and not cuda:
        print("no CUDA device here", file=sys.stderr)
        return 2
    rows, skipped = [], []
    if args.device in ("auto", "cuda"):
        for name, bf16, cl in MODES_CUDA:
            for s in args.sizes:
                spec = dict(base, device="cuda", mode=name, bf16=bf16, channels_last=cl, size=s, batch=args.batch)
                (specs if cuda else skipped).append(spec)
    context = mp.get_context("spawn")
    for spec in specs:
        with context.Pool(1) as pool:
            row = pool.apply(run_row, (spec,))
        rows.append(row)
        print(f"{row['device']:4} {row['mode']:20} {row['size']:4} px  batch {row['batch']:2}: "
              f"train {row['train_img_s']:.2f} img/s, infer {row['infer_img_s']:.2f} img/s, "
              f"peak {row['train_peak_mib']:.0f}/{row['infer_peak_mib']:.0f} MiB", flush=True)
    print()
    print(f"profile {Path(args.profile).name}; medians of {args.repeats} after one warm-up; "
          f"CPU threads {args.threads}; {platform.machine()}, Python {platform.python_version()}, torch {torch.__version__}")
    print()
    print("| device | mode | tile px | batch | train step (D+G) img/s | inference img/s | peak memory MiB (train / infer) |")
    print("| --- | --- | ---: | ---: | ---: | ---: | --- |")
    for r in rows:
        print(f"| {r['device']} ({r['card']}) | {r['mode']} | {r['size']} | {r['batch']} | {r['train_img_s']:.2f} | "
              f"{r['infer_img_s']:.2f} | {r['train_peak_mib']:.0f} / {r['infer_peak_mib']:.0f} |")
    for r in skipped:
        print(f"| cuda | {r['mode']} | {r['size']} | {r['batch']} | not measured: no CUDA | not measured: no CUDA | - |")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"rows": rows, "skipped": skipped}, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
