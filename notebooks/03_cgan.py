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
# # 03 · Conditional GAN: F_s → street layout
#
# The paper ("Generator", "Discriminator", "Implementation Details"): with the encoder of
# `02_autoencoder` frozen, a generator $\mathcal{G}$ maps the feature map $F_s$ — and
# nothing else, no noise vector — to a street image (input layer, downsampling blocks,
# residual blocks, upsampling blocks, output layer). A PatchGAN discriminator
# $\mathcal{D}$, conditioned on $F_s$, classifies each 64 × 64 patch as real or
# synthesized. Least-squares losses, one D step then one G step:
#
# $L_G = E[(D(G(F), F) - 1)^2]$, $\quad L_D = \tfrac12 E[(D(y, F) - 1)^2] + \tfrac12 E[D(G(F), F)^2]$.
#
# Variety comes from dropout that stays active at inference: six residual blocks
# (structure) and two upsampling blocks (texture) carry it; we sample at the rate G was trained
# with (the paper samples at 0.95; `06_visual` varies where it acts).
#
# `streetlib.train.train_cgan` writes `RUN/cgan/{losses.csv, last.pt, samples/}`;
# `last.pt` holds encoder and generator, all that `streetlib.synthesize` needs.
# We look at the loss curves, the sample grids saved during training, and samples of the
# final model for held-out tiles next to the real layout.

# %% tags=["parameters"]
profile = "configs/sample.yaml"  # training profile
data_dir = "data/sample"  # dataset built by 01_dataset
run_dir = "runs/sample"  # run directory; RUN/autoencoder/best.pt must exist (02_autoencoder)
steps = None  # total training steps; None: the profile's train_cgan.steps
device = "auto"  # auto, cpu or cuda
seed = None  # None: the profile's seed (also seeds the final samples)
train = True  # False: only plot an existing run (make figures)
resume = False  # continue from RUN/cgan/last.pt
n_samples = 4  # synthesized layouts per held-out tile in the final figure
n_tiles = 3  # held-out tiles in the final figure
dropout = None  # inference dropout rate (None: the rate G was trained with; the paper samples at 0.95)
model = "world"  # the shipped model shown next to this run's (None: skip)
figures_dir = "figures"  # PNG + PDF of every figure go here

# %%
from pathlib import Path

from streetlib.errors import StreetlibError
from streetlib.nn import count_parameters
from streetlib.notebook import from_repository, show, spread
from streetlib.plot import plot_image_files, plot_losses, plot_sample_rows
from streetlib.profile import load_profile
from streetlib.synthesize import load_synthesizer
from streetlib.tileset import load_manifest, read_tile, tile_ids
from streetlib.train import read_losses, train_cgan

from_repository()  # the parameters' paths start at the repository root; JupyterLab runs kernels in notebooks/

config = load_profile(profile)
if seed is not None:
    config = config.replace(seed=int(seed))
phase_dir = Path(run_dir) / "cgan"

# %% [markdown]
# ## Train

# %%
if train:
    result = train_cgan(config, data=data_dir, run=run_dir, device=device, steps=steps, resume=resume, progress=False)
    print(f"{result.step} steps in {result.seconds:.0f} s -> {result.last}")
elif not (phase_dir / "last.pt").exists():
    raise StreetlibError(f"train=False but there is no trained cGAN in {phase_dir}; run with train=True first")
losses = read_losses(phase_dir)
synth = load_synthesizer(phase_dir / "last.pt", device="cpu")
dropout = synth.dropout_rate(dropout)
print(f"generator: {count_parameters(synth.generator):,} parameters; trained {int(losses['step'].max())} steps")

# %% [markdown]
# ## Loss curves
#
# $L_D$ and $L_G$ per step, and the discriminator's mean output on real and on
# synthesized tiles (LSGAN targets: 1 real, 0 synthesized). In a healthy run neither
# loss goes to 0: a discriminator that wins outright gives the generator no gradient.

# %%
smooth = 10 if len(losses) > 50 else 0
show(plot_losses(losses, ["loss_d", "loss_g"], title=f"cGAN least-squares losses ({config.name})", smooth=smooth),
     "03_cgan_loss", figures_dir=figures_dir)
show(plot_losses(losses, ["d_real", "d_fake"], title="discriminator output (1 = real)", logy=False, smooth=smooth),
     "03_cgan_discriminator", figures_dir=figures_dir)

# %% [markdown]
# ## Samples over training
#
# Every `sample_every` steps training saves a grid for the same held-out tiles: conditions
# and real layout, $G(F_s)$ without dropout and with the training dropout. Four of them,
# spread over the run, first to last:

# %%
grids = spread(sorted((phase_dir / "samples").glob("step_*.png")), 4)
show(plot_image_files(grids, [f"step {int(p.stem.split('_')[-1])}" for p in grids]), "03_cgan_training_samples",
     figures_dir=figures_dir)

# %% [markdown]
# ## The final model on held-out tiles
#
# Real layout, then `n_samples` synthesized layouts with dropout `dropout` in all dropout
# blocks (the paper's inference setting), streets over the paper's land-use colours.

# %%
manifest = load_manifest(data_dir)
held_out = spread(tile_ids(manifest, config.loader.select_split) or tile_ids(manifest), n_tiles)
rows = []
for i, tile_id in enumerate(held_out):
    tile = read_tile(data_dir, tile_id, manifest)
    samples = synth.sample(tile, n=n_samples, dropout=dropout, seed=config.seed + i)
    rows.append({"label": tile_id, "landuse": tile.landuse, "real": tile.streets, "samples": samples})
show(plot_sample_rows(rows, max_samples=n_samples), "03_cgan_samples", figures_dir=figures_dir)

# %% [markdown]
# ## The shipped model on cities it never saw
#
# streetlib ships a model trained for hours on OpenStreetMap extracts worldwide
# (`load_synthesizer()`; its card is `streetlib/models/MODEL_CARD.md`) with 16 tiles of its
# three test areas (Las Palmas, Andorra, Porto Alegre), which no training or model choice ever
# used. The 16 tiles: real, then two of the shipped model's layouts each; then four of them
# next to this run's model, same conditions, same seeds.

# %%
from streetlib.models import load_test_tiles

if model:
    shipped = load_synthesizer(model)
    tested = load_test_tiles(model)
    rows = [{"label": t.id, "landuse": t.landuse, "real": t.streets, "samples": shipped.sample(t, n=2, seed=config.seed + i)}
            for i, t in enumerate(tested)]
    show(plot_sample_rows(rows, max_samples=2, per_line=2), f"03_cgan_{model}_test_tiles", figures_dir=figures_dir)
    both = [{"label": t.id, "landuse": t.landuse, "real": t.streets,
             "samples": [shipped.sample(t, n=1, seed=config.seed)[0], synth.sample(t, n=1, seed=config.seed)[0]]}
            for t in spread(tested, 4)]
    show(plot_sample_rows(both, titles=[f"shipped model ({model})", f"this run ({config.name})"]),
         f"03_cgan_{model}_vs_{config.name}", figures_dir=figures_dir)
