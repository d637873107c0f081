"""Models shipped inside the package: trained encoder + generator, ready to sample without training.

Each model is one file ``streetlib/models/NAME.pt`` (a streetlib checkpoint of kind
``cgan`` holding only the encoder and G, in fp16, loadable with
``torch.load(weights_only=True)``) with its card ``NAME.md`` beside it. The
checkpoint's ``extra`` records what it was trained on and how: the profile and the
data recipe with their SHA-256s, steps, wall time, machine and validation scores.

:func:`streetlib.synthesize.load_synthesizer` takes a model name wherever it takes a
checkpoint path: ``load_synthesizer("world")``, or ``load_synthesizer()`` for
:data:`DEFAULT_MODEL`.
"""

from __future__ import annotations

from pathlib import Path

from streetlib.errors import StreetlibError

#: where the shipped models live
MODELS_DIR = Path(__file__).resolve().parent
#: the model used when none is named
DEFAULT_MODEL = "world"
#: largest shipped file, in bytes (the repository keeps every file under 25 MB)
MAX_BYTES = 25 * 2**20


def available() -> list[str]:
    """Names of the shipped models."""
    return sorted(p.stem for p in MODELS_DIR.glob("*.pt"))


def model_path(name: str) -> Path:
    """The file of a shipped model, by name (``world``)."""
    path = MODELS_DIR / f"{name}.pt"
    if not path.is_file():
        names = ", ".join(available()) or "none"
        raise StreetlibError(f"no shipped model named {name!r} (shipped: {names}); or pass a checkpoint path")
    return path


def resolve_checkpoint(checkpoint: str | Path | None) -> Path:
    """A checkpoint path for a path, a shipped model name, or ``None`` (:data:`DEFAULT_MODEL`).

    A string without a path separator or suffix that is not an existing file names a
    shipped model.
    """
    if checkpoint is None:
        return model_path(DEFAULT_MODEL)
    path = Path(checkpoint)
    if isinstance(checkpoint, str) and not path.exists() and path.suffix == "" and path.name == checkpoint:
        return model_path(checkpoint)
    return path
