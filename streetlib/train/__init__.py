"""Training: autoencoder pretraining, then the conditional GAN; checkpoints that resume exactly.

Paper ("Implementation Details"): A is pretrained alone with an L2
reconstruction loss, Adam (lr 2e-4, betas 0.5/0.999), lr x0.1 every 300
steps, and the best model on a held-out set is kept. Then the encoder is
frozen and the cGAN is trained with least-squares losses, alternating one D
step and one G step.

Modules, one concern each:

- :mod:`~streetlib.train.autoencoder`: :func:`train_autoencoder`
- :mod:`~streetlib.train.cgan`: :func:`train_cgan`, :func:`cgan_step`
- :mod:`~streetlib.train.losses`: the paper's least-squares losses
- :mod:`~streetlib.train.loop`: the loop both phases run (logging, hooks,
  checkpoint cadence, stop flag), :class:`TrainResult`, learning-rate schedules
- :mod:`~streetlib.train.data`: batches as a pure function of (seed, step)
- :mod:`~streetlib.train.checkpoint`: the checkpoint format, atomic saves,
  ``weights_only`` loads, architecture checks, :func:`export_model`, :func:`average_snapshots`
- :mod:`~streetlib.train.distributed`: ``torchrun`` / DistributedDataParallel

Run directory (``Profile.run``, default ``runs/<profile name>``): one folder per
phase, ``autoencoder/`` and ``cgan/``, described in their modules.

Resume (``resume=True``) reloads ``last.pt``: weights, optimizer and
scheduler state, step, RNG states; the data order is a pure function of
(seed, epoch, step), so on one CPU process N steps + resume + M steps gives
the same weights as N + M steps straight. Under DDP the same holds for the
weights' data, but dropout masks on ranks > 0 are reseeded at resume.
"""

from streetlib.train.autoencoder import condition_views, heldout_l2, train_autoencoder
from streetlib.train.cgan import cgan_step, generator_average, train_cgan
from streetlib.train.checkpoint import (
    AUTOENCODER,
    CGAN,
    CHECKPOINT_FORMAT,
    average_snapshots,
    checkpoint_profile,
    export_model,
    export_resume_state,
    freeze,
    load_checkpoint,
    load_encoder,
    load_weights,
    save_checkpoint,
)
from streetlib.train.data import StepBatches, heldout_batch
from streetlib.train.distributed import fingerprint
from streetlib.train.loop import LinearDecay, TrainResult, read_losses, resolve_device, seed_everything
from streetlib.train.losses import lsgan_discriminator_loss, lsgan_generator_loss

__all__ = [
    "AUTOENCODER",
    "CGAN",
    "CHECKPOINT_FORMAT",
    "LinearDecay",
    "StepBatches",
    "TrainResult",
    "average_snapshots",
    "cgan_step",
    "checkpoint_profile",
    "condition_views",
    "export_model",
    "export_resume_state",
    "fingerprint",
    "freeze",
    "generator_average",
    "heldout_batch",
    "heldout_l2",
    "load_checkpoint",
    "load_encoder",
    "load_weights",
    "lsgan_discriminator_loss",
    "lsgan_generator_loss",
    "read_losses",
    "resolve_device",
    "save_checkpoint",
    "seed_everything",
    "train_autoencoder",
    "train_cgan",
]
