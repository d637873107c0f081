# ---
# jupyter:
#   jupytext:
#     cell_metadata_filter: tags,-all
#     formats: ipynb,py:percent
#     notebook_metadata_filter: kernelspec,jupytext,-jupytext.text_representation.jupytext_version
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#   kernelspec:
#     display_name: Python 3 (ipykernel)
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 02 · Autoencoder pretraining: conditions → feature map F_s
#
# The paper ("Autoencoder", "Implementation Details") first trains an autoencoder
# $\mathcal{A}$ alone. Its input is the three condition images of a tile — elevation,
# population density and land use — and its encoder compresses them into a feature map
# $F_s$ at 1/8 of the tile size (64 × 64 for the paper's 512 px tiles). The decoder is
# symmetric. Loss: L2 reconstruction; Adam, lr 2e-4, betas (0.5, 0.999), lr × 0.1 every
# 300 steps; the model that is best on the held-out set is kept and then frozen: the
# generator of `03_cgan` sees the conditions only through $F_s$.
#
# Here `streetlib.train.train_autoencoder` does this for a training *profile*
# (`configs/sample.yaml`: CPU, small widths, 128 px tiles so $F_s$ is 16 × 16;
# `configs/paper.yaml`: the paper's scale on a GPU). It writes
# `RUN/autoencoder/{losses.csv, best.pt, last.pt, samples/}`.
#
# What we look at: the training and held-out L2 curves, and held-out tiles next to their
# reconstructions (if $F_s$ cannot reconstruct the conditions, the generator cannot follow them).

# %% tags=["parameters"]
profile = "configs/sample.yaml"  # training profile
data_dir = "data/sample"  # dataset built by 01_dataset
run_dir = "runs/sample"  # run directory (RUN/autoencoder/ is written)
steps = None  # total training steps; None: the profile's train_autoencoder.steps
device = "auto"  # auto, cpu or cuda
seed = None  # None: the profile's seed
train = True  # False: only plot an existing run (make figures)
resume = False  # continue from RUN/autoencoder/last.pt
n_tiles = 4  # held-out tiles in the reconstruction figure
figures_dir = "figures"  # PNG + PDF of every figure go here

# %%
from pathlib import Path

import pandas as pd
import torch

from streetlib.errors import StreetlibError
from streetlib.nn import count_parameters, define_autoencoder
from streetlib.notebook import from_repository, show, show_table
from streetlib.plot import plot_losses, plot_reconstructions
from streetlib.profile import load_profile
from streetlib.train import (
    checkpoint_profile,
    condition_views,
    heldout_batch,
    load_checkpoint,
    read_losses,
    train_autoencoder,
)

from_repository()  # the parameters' paths start at the repository root; JupyterLab runs kernels in notebooks/

config = load_profile(profile)
if seed is not None:
    config = config.replace(seed=int(seed))
phase_dir = Path(run_dir) / "autoencoder"

# %% [markdown]
# ## Train
#
# One call; with `train=False` the notebook only reads what an earlier run wrote.

# %%
if train:
    result = train_autoencoder(config, data=data_dir, run=run_dir, device=device, steps=steps, resume=resume, progress=False)
    print(f"{result.step} steps in {result.seconds:.0f} s; best held-out model: {result.best}")
elif not (phase_dir / "best.pt").exists():
    raise StreetlibError(f"train=False but there is no trained autoencoder in {phase_dir}; run with train=True first")
losses = read_losses(phase_dir)
payload = load_checkpoint(phase_dir / "best.pt", kind="autoencoder")
trained = checkpoint_profile(payload, phase_dir / "best.pt")
model = define_autoencoder(trained.encoding.channels, trained.autoencoder, trained.tile_size_px)
model.load_state_dict(payload["models"]["autoencoder"])
model.eval()
print(f"autoencoder: {count_parameters(model):,} parameters; F_s = {trained.autoencoder.feature_channels} x "
      f"{trained.tile_size_px // 8} x {trained.tile_size_px // 8} for {trained.tile_size_px} px tiles")

# %% [markdown]
# ## Loss curve
#
# Training L2 per step (on augmented training batches) and the held-out L2 on the
# `loader.select_split` tiles at every `eval_every` steps; `best.pt` is the minimum of the latter.

# %%
show(plot_losses(losses, ["l2", "heldout_l2"], title=f"autoencoder L2 ({config.name})", smooth=10 if len(losses) > 50 else 0),
     "02_autoencoder_loss", figures_dir=figures_dir)
heldout = losses.dropna(subset=["heldout_l2"]) if "heldout_l2" in losses else losses.iloc[0:0]
if len(heldout):
    best = heldout.loc[heldout["heldout_l2"].idxmin()]
    print(f"best held-out L2 {best['heldout_l2']:.4f} at step {int(best['step'])} of {int(losses['step'].max())}")

# %% [markdown]
# ## Held-out tiles: inputs vs reconstructions
#
# Each band as the network sees it (after `streetlib.encoding`): elevation centred on
# the tile mean (in units of 100 m), population log-scaled to [0, 1], land-use code / 9.

# %%
batch = heldout_batch(trained, Path(data_dir), trained.loader.select_split, n=n_tiles)
with torch.no_grad():
    reconstruction, features = model(batch["condition"])
fig = plot_reconstructions(condition_views(batch["condition"], trained), condition_views(reconstruction, trained), batch["ids"])
show(fig, "02_autoencoder_reconstructions", figures_dir=figures_dir)
per_band = ((reconstruction - batch["condition"]) ** 2).mean(dim=(0, 2, 3))
names = list(condition_views(batch["condition"][:1], trained)[0])
show_table(pd.DataFrame({"band": names, "held-out L2": per_band.numpy()}).set_index("band"),
           caption=f"reconstruction error per band, {len(batch['ids'])} held-out tiles")
