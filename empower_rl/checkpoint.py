"""Checkpoints: everything a run needs to continue, written atomically.

A checkpoint holds the algorithm (actor, critic, optimizer), the reward pipeline (networks,
normalizers, their optimizers), the frame counter and the RNG states of this process. It is
written to a temporary file, synced to disk and renamed, so an interrupted save (kill -9,
preemption) never corrupts the last good checkpoint; the one before it is kept too
(``checkpoints/previous.pt``). Loading checks each candidate (it unpickles, its frame count
is a non-negative integer, its tensors are finite) and falls back from ``last.pt`` to
``previous.pt`` with one warning line. A state with non-finite weights is never written: the
last good checkpoint stays (one warning line).

Replay algorithms (SAC, DDPG+HER) also keep their replay buffer beside it
(``checkpoints/replay/``: TorchRL's ``ReplayBuffer.dumps`` of the buffer, which restores the
storage in place, the write cursor and the write count, and the frame count it belongs to),
so a resumed off-policy run samples from the same experience instead of refilling an empty
buffer. It is written to ``replay.tmp/`` and swapped in by renames; on resume a replay whose
frame count differs from the checkpoint's is not used (one warning), never mixed in.

A run saves and restores through one :class:`Checkpointer`, which knows what it saved when.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
import shutil
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import torch
from omegaconf import DictConfig, OmegaConf

from empower_rl.errors import ConfigError
from empower_rl.timing import Timer

CHECKPOINT_DIR = "checkpoints"
LAST = "last.pt"
PREVIOUS = "previous.pt"  # the checkpoint before last.pt, the fallback when last.pt is damaged
REPLAY = "replay"


def rng_state() -> dict[str, Any]:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}


def set_rng_state(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])


def check_fits(module: torch.nn.Module, state: dict[str, Any], *, part: str, source: str) -> None:
    """Refuse in one line (:class:`ConfigError`, ``source`` first: ``resume=<path>``, a run
    directory) a state that ``module.load_state_dict`` would not take: keys missing or
    unexpected, or a tensor of another shape. That is a checkpoint of another config (reward,
    algorithm, env) or of an older empower-rl whose modules held other buffers; the checkpoint
    keeps its run's config (``load(resume)["config"]``) to compare."""
    expected = module.state_dict()
    missing = [k for k in expected if k not in state]
    unexpected = [k for k in state if k not in expected]
    shapes = [k for k in expected if k in state and isinstance(state[k], torch.Tensor)
              and tuple(state[k].shape) != tuple(expected[k].shape)]
    what = []
    if missing:
        what.append(f"{len(missing)} missing ({missing[0]}{', ...' if len(missing) > 1 else ''})")
    if unexpected:
        what.append(f"{len(unexpected)} unexpected ({unexpected[0]}{', ...' if len(unexpected) > 1 else ''})")
    if shapes:
        k = shapes[0]
        what.append(f"{len(shapes)} of another shape ({k}: {tuple(state[k].shape)}, here {tuple(expected[k].shape)})")
    if what:
        raise ConfigError(f"{source}: the checkpoint's {part} state does not fit this code's {part}: keys "
                          f"{'; '.join(what)}. It was written by another config or another version of "
                          "empower-rl; nothing was loaded")


def restore(module: torch.nn.Module, state: dict[str, Any], *, part: str, source: str) -> None:
    """``module.load_state_dict(state)`` after :func:`check_fits`."""
    check_fits(module, state, part=part, source=source)
    module.load_state_dict(state)


def nonfinite(state: Any, prefix: str = "") -> str | None:
    """The key path of the first floating-point tensor in ``state`` holding NaN or inf."""
    if isinstance(state, torch.Tensor):
        return prefix or "." if state.is_floating_point() and not torch.isfinite(state).all() else None
    if isinstance(state, dict):
        items = state.items()
    elif isinstance(state, (list, tuple)):
        items = enumerate(state)
    else:
        return None
    for key, value in items:
        found = nonfinite(value, f"{prefix}.{key}" if prefix else str(key))
        if found is not None:
            return found
    return None


def save(run_dir: str | os.PathLike, state: dict[str, Any], *, name: str = LAST) -> Path | None:
    """Write ``state`` to ``run_dir/checkpoints/<name>`` atomically, the replaced ``last.pt``
    becoming ``previous.pt``; return the path, or None (one warning) when ``state`` holds
    non-finite values: such a checkpoint is never written, the last good one stays."""
    bad = nonfinite(state)
    if bad is not None:
        warnings.warn(f"checkpoint not written at frame {state.get('frames')}: {bad} is not finite; "
                      f"the last good checkpoint is kept", stacklevel=2)
        return None
    directory = Path(run_dir) / CHECKPOINT_DIR
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / name
    tmp = path.with_suffix(".tmp")
    with open(tmp, "wb") as f:
        torch.save(state, f)
        f.flush()
        os.fsync(f.fileno())  # on disk before the rename makes it the checkpoint
    if name == LAST and path.exists():
        os.replace(path, directory / PREVIOUS)  # a kill between the renames leaves previous.pt
    os.replace(tmp, path)
    return path


def candidates(resume: str | os.PathLike) -> list[Path]:
    """The checkpoint files ``resume=`` names, newest first: a ``.pt`` file, or a run
    directory's ``last.pt`` then ``previous.pt``."""
    path = Path(resume).expanduser()
    if path.is_dir():
        return [p for p in (path / CHECKPOINT_DIR / LAST, path / CHECKPOINT_DIR / PREVIOUS) if p.is_file()]
    return [path] if path.is_file() else []


def resolve(resume: str | os.PathLike) -> Path:
    """The newest checkpoint file that ``resume=`` names (not yet checked: see :func:`load`)."""
    found = candidates(resume)
    if not found:
        raise ConfigError(
            f"resume={resume}: no such checkpoint; pass a run directory holding "
            f"{CHECKPOINT_DIR}/{LAST} or a checkpoint .pt file"
        )
    return found[0]


def _check(state: Any) -> None:
    if not isinstance(state, dict) or "frames" not in state:
        raise ValueError("not an empower-rl checkpoint (no frame count)")
    frames = state["frames"]
    if isinstance(frames, bool) or not isinstance(frames, int) or frames < 0:
        raise ValueError(f"frame count {frames!r} is not a non-negative integer")
    bad = nonfinite(state)
    if bad is not None:
        raise ValueError(f"{bad} is not finite")


def load_checked(resume: str | os.PathLike) -> tuple[Path, dict[str, Any]]:
    """The newest intact checkpoint that ``resume=`` names and its path. A damaged
    ``last.pt`` (truncated by a kill, bad frame count, non-finite values) falls back to
    ``previous.pt`` with one warning line; none intact is a :class:`ConfigError`."""
    problems = []
    for path in candidates(resume) or [resolve(resume)]:  # resolve raises the no-such-checkpoint error
        try:
            state = torch.load(path, map_location="cpu", weights_only=False)
            _check(state)
        except Exception as err:  # unpickling a truncated file raises many kinds
            problems.append(f"{path.name}: {str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__}")
            continue
        if problems:
            warnings.warn(f"resume={resume}: {problems[0]} is damaged; using {path.name} "
                          f"(frame {state['frames']})", stacklevel=2)
        return path, state
    raise ConfigError(f"resume={resume}: no intact checkpoint ({'; '.join(problems)})")


def load(resume: str | os.PathLike) -> dict[str, Any]:
    """The newest intact checkpoint's state (see :func:`load_checked`)."""
    return load_checked(resume)[1]


LOCK = ".lock"  # in the run directory: the training process's PID, under its exclusive flock


@contextlib.contextmanager
def hold(run_dir: str | os.PathLike) -> Iterator[None]:
    """One training process per run directory: an exclusive ``flock`` on ``<run dir>/.lock``,
    which holds the holder's PID. The kernel drops the lock when the process ends, kill -9
    included, so the lock of a killed run never blocks ``resume=auto``; the file stays once
    training began (only a refusal before training removes the file it created, still locked),
    and the next holder writes its own PID. A second process gets a one-line
    :class:`ConfigError` naming the holder's PID before it writes anything, instead of two runs
    interleaving their checkpoints and CSV rows (which happened by hand: a background run that
    ignored SIGINT kept writing while a second one started). The descriptor is not inherited
    by the collector's spawned workers, so they never hold it past the trainer."""
    path = Path(run_dir)
    made_dir = not path.exists()
    path.mkdir(parents=True, exist_ok=True)
    made_lock = not (path / LOCK).exists()
    fd = _open_locked(path)
    try:
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    except ConfigError:
        # refused before training (a bad pairing found while building): leave the directory as it
        # was. The lock file goes while still locked; a process that opened it meanwhile finds the
        # path no longer names its file and opens it again (see _open_locked).
        if made_lock:
            (path / LOCK).unlink(missing_ok=True)
        if made_dir and not any(path.iterdir()):
            path.rmdir()
        raise
    finally:
        os.close(fd)  # releases the lock


def _open_locked(path: Path) -> int:
    """A descriptor of ``path/LOCK`` under this process's exclusive flock, or the one-line
    refusal; retried when the file was removed between opening and locking it."""
    while True:
        fd = os.open(path / LOCK, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            _lock(fd, path)
            if os.path.samestat(os.fstat(fd), os.stat(path / LOCK)):
                return fd
        except FileNotFoundError:
            pass  # removed after we locked it: open the new one
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)


def check_free(run_dir: str | os.PathLike) -> None:
    """The one-line refusal of :func:`hold`, without keeping the lock or writing anything (the
    command line checks before Hydra writes its files into the run directory)."""
    lock = Path(run_dir) / LOCK
    try:
        fd = os.open(lock, os.O_RDONLY | os.O_CLOEXEC)
    except FileNotFoundError:
        return  # no run has trained here (or none since this code)
    try:
        _lock(fd, Path(run_dir))
    finally:
        os.close(fd)


def holder(run_dir: str | os.PathLike) -> int | None:
    """The PID written by the process that holds (or last held) ``run_dir``'s lock."""
    try:
        return int((Path(run_dir) / LOCK).read_text().strip())
    except (OSError, ValueError):
        return None


def _lock(fd: int, path: Path) -> None:
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        pid = holder(path)
        if pid is None or pid == os.getpid():  # a PID not written yet, or this process's own run
            who, stop = ("this process" if pid else "another process"), "stop it (SIGTERM checkpoints it)"
        else:
            who, stop = f"process {pid}", f"stop it with kill {pid} (SIGTERM checkpoints it)"
        raise ConfigError(f"hydra.run.dir={path}: {who} is training in this run directory; wait for it or "
                          f"{stop}, or choose another hydra.run.dir") from None


def existing(run_dir: str | os.PathLike) -> Path | None:
    """The newest checkpoint file of a run already in ``run_dir``, if any (not yet checked)."""
    found = candidates(run_dir) if Path(run_dir).is_dir() else []
    return found[0] if found else None


def save_replay(run_dir: str | os.PathLike, buffer, *, frames: int) -> Path:
    """Write ``buffer`` (``buffer.dumps``) to ``run_dir/checkpoints/replay`` with the frame
    count it belongs to (see the module docstring); return the directory."""
    directory = Path(run_dir) / CHECKPOINT_DIR
    final, tmp, old = directory / REPLAY, directory / f"{REPLAY}.tmp", directory / f"{REPLAY}.old"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    buffer.dumps(tmp / "buffer")
    (tmp / "frames").write_text(str(int(frames)))
    shutil.rmtree(old, ignore_errors=True)
    if final.exists():
        os.replace(final, old)
    os.replace(tmp, final)
    shutil.rmtree(old, ignore_errors=True)
    return final


def load_replay(resume: str | os.PathLike, buffer, *, frames: int) -> int:
    """Restore ``buffer`` (``buffer.loads``) from the replay saved beside the checkpoint
    ``resume`` names, if it belongs to ``frames``; return the transitions restored (0: none)."""
    directory = resolve(resume).parent / REPLAY
    if not (directory / "frames").is_file() or not (directory / "buffer").is_dir():
        warnings.warn(f"resume={resume}: no saved replay buffer in {directory}; it refills from empty",
                      stacklevel=2)
        return 0
    saved = int((directory / "frames").read_text())
    if saved != frames:
        warnings.warn(f"resume={resume}: the saved replay buffer is from frame {saved}, the checkpoint "
                      f"from frame {frames}; not used, it refills from empty", stacklevel=2)
        return 0
    buffer.loads(directory / "buffer")
    return len(buffer)


class Checkpointer:
    """What a run saved when. :meth:`save` writes the run's state (the algorithm, the reward
    pipeline, the frame count, the RNG states and the resolved ``cfg``), and the replay buffer
    beside it when ``replay`` is set, unless that frame count is saved already;
    :meth:`restore` loads a checkpoint into the same pieces; :meth:`kept` says which
    checkpoint stays (the line a stopped or killed run ends with).

    ``saved_at`` is the frame count of the last checkpoint written to ``run_dir``, or of the
    one a run resumed from there; None before either.
    """

    def __init__(self, run_dir: str | os.PathLike, cfg: DictConfig, *, algorithm: torch.nn.Module,
                 reward: torch.nn.Module, replay: bool) -> None:
        self.run_dir, self.cfg = Path(run_dir), cfg
        self.algorithm, self.reward, self.replay = algorithm, reward, replay
        self.saved_at: int | None = None

    def restore(self, state: dict[str, Any], *, source: str | os.PathLike) -> None:
        """Load ``state``, the checkpoint that ``resume=source`` named: the algorithm's and the
        reward's state (both checked to fit before either loads), the RNG states and the
        replay buffer saved with it."""
        for module, part in ((self.algorithm, "algorithm"), (self.reward, "reward")):
            check_fits(module, state[part], part=part, source=f"resume={source}")
        self.algorithm.load_state_dict(state["algorithm"])
        self.reward.load_state_dict(state["reward"])
        set_rng_state(state["rng"])
        frames = int(state["frames"])
        if self.replay:
            load_replay(source, self.algorithm.buffer, frames=frames)
        if Path(source).resolve() == self.run_dir.resolve():  # the run's own: nothing new to save yet
            self.saved_at = frames

    def save(self, frames: int, *, timer: Timer | None = None) -> None:
        """Checkpoint the run at ``frames`` (timed as ``checkpoint`` on ``timer``); nothing when
        ``frames`` is saved already, and nothing new when the weights are not finite (:func:`save`)."""
        with (timer or Timer())("checkpoint"):
            if self.saved_at == frames:
                return
            path = save(self.run_dir, {"algorithm": self.algorithm.state_dict(), "reward": self.reward.state_dict(),
                                       "frames": frames, "rng": rng_state(),
                                       "config": OmegaConf.to_container(self.cfg, resolve=True)})
            if path is not None:
                self.saved_at = frames
                if self.replay:
                    save_replay(self.run_dir, self.algorithm.buffer, frames=frames)

    def kept(self) -> str:
        """Which checkpoint stays: ``checkpoint <path> (frame <n>)``, or that there is none yet."""
        last = existing(self.run_dir)
        if last is None:
            return "no checkpoint written yet"
        return f"checkpoint {last}" + (f" (frame {self.saved_at})" if self.saved_at is not None else "")
