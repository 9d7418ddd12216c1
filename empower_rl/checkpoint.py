"""Checkpoints: everything a run needs to continue, written atomically.

A checkpoint holds the algorithm (actor, critic, optimizer), the reward pipeline (networks,
normalizers, their optimizers), the frame counter and the RNG states of this process. It is
written to a temporary file and renamed, so an interrupted save never corrupts the last good
checkpoint.
"""

from __future__ import annotations

import os
import random
from pathlib import Path
from typing import Any

import numpy as np
import torch

from empower_rl.config import ConfigError

CHECKPOINT_DIR = "checkpoints"
LAST = "last.pt"


def rng_state() -> dict[str, Any]:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])


def save(run_dir: str | os.PathLike, state: dict[str, Any], *, name: str = LAST) -> Path:
    """Write ``state`` to ``run_dir/checkpoints/<name>`` atomically; return the path."""
    directory = Path(run_dir) / CHECKPOINT_DIR
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    tmp = path.with_suffix(".tmp")
    torch.save(state, tmp)
    os.replace(tmp, path)
    return path


def resolve(resume: str | os.PathLike) -> Path:
    """The checkpoint file that ``resume=`` names: a ``.pt`` file or a run directory."""
    path = Path(resume).expanduser()
    if path.is_dir():
        path = path / CHECKPOINT_DIR / LAST
    if not path.is_file():
        raise ConfigError(
            f"resume={resume}: no such checkpoint; pass a run directory holding "
            f"{CHECKPOINT_DIR}/{LAST} or a checkpoint .pt file"
        )
    return path


def load(resume: str | os.PathLike) -> dict[str, Any]:
    return torch.load(resolve(resume), map_location="cpu", weights_only=False)


def existing(run_dir: str | os.PathLike) -> Path | None:
    """The last checkpoint of a run already in ``run_dir``, if any."""
    path = Path(run_dir) / CHECKPOINT_DIR / LAST
    return path if path.is_file() else None
