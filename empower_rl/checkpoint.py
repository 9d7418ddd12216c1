"""Checkpoints: everything a run needs to continue, written atomically.

A checkpoint holds the algorithm (actor, critic, optimizer), the reward pipeline (networks,
normalizers, their optimizers), the frame counter and the RNG states of this process. It is
written to a temporary file and renamed, so an interrupted save never corrupts the last good
checkpoint.

Replay algorithms (SAC, DDPG+HER) also keep their replay buffer beside it
(``checkpoints/replay/``: the stored transitions, oldest first, as a memory-mapped
TensorDict, and the frame count they belong to), so a resumed off-policy run samples from
the same experience instead of refilling an empty buffer. It is written to
``replay.tmp/`` and swapped in by renames; on resume a replay whose frame count differs from
the checkpoint's is not used (one warning), never mixed in.
"""

from __future__ import annotations

import os
import random
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch

from empower_rl.config import ConfigError

CHECKPOINT_DIR = "checkpoints"
LAST = "last.pt"
REPLAY = "replay"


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


def buffer_contents(buffer):
    """The transitions a TorchRL replay buffer holds, oldest first ``[len(buffer)]``: a full
    round-robin storage is rotated at its write cursor, so re-extending a fresh buffer with
    them rebuilds the same episodes in the same order (HER reads episode ends from it)."""
    n = len(buffer)
    data = buffer.storage[:n]
    cursor = buffer.write_count % n if n else 0
    if n == len(buffer.storage) and cursor:  # wrapped: the oldest transition is at the cursor
        data = torch.cat([data[cursor:], data[:cursor]])
    return data


def save_replay(run_dir: str | os.PathLike, buffer, *, frames: int) -> Path:
    """Write ``buffer``'s transitions to ``run_dir/checkpoints/replay`` (see the module
    docstring); return the directory."""
    directory = Path(run_dir) / CHECKPOINT_DIR
    final, tmp, old = directory / REPLAY, directory / f"{REPLAY}.tmp", directory / f"{REPLAY}.old"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    if len(buffer):
        buffer_contents(buffer).memmap(tmp / "data")
    (tmp / "frames").write_text(str(int(frames)))
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        os.replace(final, old)
    os.replace(tmp, final)
    shutil.rmtree(old, ignore_errors=True)
    return final


def load_replay(resume: str | os.PathLike, buffer, *, frames: int) -> int:
    """Refill ``buffer`` from the replay saved beside the checkpoint ``resume`` names, if it
    belongs to ``frames``; return the number of transitions restored (0: none)."""
    directory = resolve(resume).parent / REPLAY
    if not (directory / "frames").is_file():
        warnings.warn(f"resume={resume}: no saved replay buffer in {directory}; it refills from empty",
                      stacklevel=2)
        return 0
    saved = int((directory / "frames").read_text())
    if saved != frames:
        warnings.warn(f"resume={resume}: the saved replay buffer is from frame {saved}, the checkpoint "
                      f"from frame {frames}; not used, it refills from empty", stacklevel=2)
        return 0
    if not (directory / "data").exists():
        return 0
    from tensordict import TensorDict

    data = TensorDict.load_memmap(directory / "data")
    buffer.extend(data)
    return len(data)
