"""The paper's least-squares (LSGAN) losses, eqs. (2) and (3); raw patch scores in, scalars out."""

from __future__ import annotations

import torch


def lsgan_discriminator_loss(d_real: torch.Tensor, d_fake: torch.Tensor) -> torch.Tensor:
    """Paper eq. (3): L_D = 1/2 E[(D(y, F) - 1)^2] + 1/2 E[D(G(F), F)^2].

    Parameters
    ----------
    d_real, d_fake : float, any shape (one raw score per patch); means over all elements

    Returns
    -------
    scalar float tensor, >= 0
    """
    return 0.5 * torch.mean((d_real - 1.0) ** 2) + 0.5 * torch.mean(d_fake**2)


def lsgan_generator_loss(d_fake: torch.Tensor) -> torch.Tensor:
    """Paper eq. (2): L_G = E[(D(G(F), F) - 1)^2]. ``d_fake``: raw patch scores, any shape."""
    return torch.mean((d_fake - 1.0) ** 2)
