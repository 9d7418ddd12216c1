"""The one module that talks to W&B, CSV and TensorBoard (torchrl.record.loggers).

CSV is always on (``<run dir>/csv/scalars/<metric>.csv``, one ``step,value`` row per log);
``logger=wandb`` (the default) adds a W&B run under ``<run dir>/wandb``, offline unless
``logger.mode`` (or the ``WANDB_MODE`` variable, which wins) says otherwise (``wandb sync <run
dir>/wandb/offline-run-*`` uploads it later), ``logger=tensorboard`` adds event files,
``logger=csv`` is CSV alone.

A resumed run continues its logs: each CSV keeps one monotonic frame axis (rows past the
checkpoint's frame, written after it by the interrupted attempt, are dropped first), and the
W&B run keeps its id (``<run dir>/wandb/run_id``), so the dashboard shows one run. Metric names are namespaced: ``train/``, ``eval/``,
``reward/extrinsic``, ``reward/intrinsic/<name>``, ``loss/<name>``, ``perf/frames_per_s``.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from torchrl.record.loggers import Logger
from torchrl.record.loggers.csv import CSVLogger
from tqdm.auto import tqdm


class RunLogger:
    """Fans metrics out to every configured backend and drives the console: one line naming
    the run and where it writes, then (:meth:`open_progress`) the progress bar.

    Args:
        run_dir: the Hydra run directory.
        backends: extra backends besides CSV: any of ``"wandb"``, ``"tensorboard"``.
        mode: W&B's mode, ``offline``/``online``/``disabled`` (``WANDB_MODE`` wins when set).
        name: the run's name (W&B run name); ``group``/``tags`` group runs of a sweep.
        config: the resolved config, logged as hyperparameters.
        total_frames, start_frame: the frame budget and where a resumed run starts.
    """

    def __init__(
        self,
        run_dir: str | os.PathLike,
        *,
        backends: Sequence[str] = (),
        mode: str = "offline",
        name: str = "run",
        project: str = "empower-rl",
        group: str | None = None,
        tags: Sequence[str] = (),
        config: Mapping[str, Any] | None = None,
        total_frames: int,
        start_frame: int = 0,
        progress: bool = True,
    ) -> None:
        run_dir = Path(run_dir)
        trim_csv(run_dir / "csv" / "scalars", start_frame)
        self.loggers: list[Logger] = [CSVLogger(exp_name="csv", log_dir=str(run_dir))]
        mode = os.environ.get("WANDB_MODE") or mode
        mode = "offline" if mode == "dryrun" else mode
        writes = ["CSV"]
        for backend in backends:
            if backend not in BACKENDS:
                raise ValueError(f"logger backend {backend!r}: choose from {', '.join(BACKENDS)}")
            if backend == "wandb" and mode == "disabled":
                continue
            logger, what = BACKENDS[backend](run_dir, mode=mode, name=name, project=project, group=group,
                                             tags=tags, config=config)
            self.loggers.append(logger)
            writes.append(what)
        if config is not None:
            for logger in self.loggers:
                if logger.__class__.__name__ == "TensorboardLogger":  # scalars only: dotted keys
                    logger.log_hparams(flat_scalars(config))
                elif logger.__class__.__name__ != "WandbLogger":  # W&B got it in init
                    logger.log_hparams(dict(config))
        where = "continuing at frame {:,} in".format(start_frame) if start_frame else "writing to"
        print(f"{name}: {where} {shown_path(run_dir)} ({', '.join(writes)})", file=sys.stderr, flush=True)
        self.name, self.total_frames, self.start_frame, self.progress = name, total_frames, start_frame, progress
        self.bar: tqdm | None = None

    def open_progress(self) -> None:
        """Draw the progress bar, once the collector's worker processes have started (what
        they print at start-up then comes before it, not through it)."""
        if self.bar is None:
            self.bar = tqdm(
                total=self.total_frames,
                initial=self.start_frame,
                unit="frame",
                unit_scale=True,
                dynamic_ncols=True,
                disable=not self.progress,
                desc=self.name,
            )

    def log(self, metrics: Mapping[str, float], *, step: int) -> None:
        """Log ``metrics`` at frame ``step`` to every backend."""
        for logger in self.loggers:
            logger.log_metrics(dict(metrics), step=step)

    def log_videos(self, files: Mapping[str, Path], *, step: int) -> None:
        """Log GIF files (``{name: path}``, already under the run directory) to W&B at frame
        ``step`` (TorchRL's per-group step keys, as scalars get). TorchRL's
        ``WandbLogger.log_video`` encodes a tensor and needs moviepy; a ``wandb.Video`` of the
        file needs nothing more. CSV and TensorBoard keep the files only."""
        for logger in self.loggers:
            if logger.__class__.__name__ == "WandbLogger":
                import wandb

                logger.log_metrics({name: wandb.Video(str(path), format="gif") for name, path in files.items()},
                                   step=step)

    def advance(self, frames: int, postfix: Mapping[str, float]) -> None:
        """Move the progress bar (frames done, frames/s and time left come from tqdm)."""
        self.open_progress()
        self.bar.update(frames)
        self.bar.set_postfix({k: f"{v:.3g}" for k, v in postfix.items()}, refresh=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
        for logger in self.loggers:
            if logger.__class__.__name__ == "WandbLogger":
                logger.experiment.finish()


def flat_scalars(config: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """``config`` as TensorBoard's hparams take it: nested keys dotted (``algorithm.lr``),
    numbers, strings and booleans as they are, anything else (a list, None) as its text."""
    out: dict[str, Any] = {}
    for key, value in config.items():
        if isinstance(value, Mapping):
            out.update(flat_scalars(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value if isinstance(value, (bool, int, float, str)) else str(value)
    return out


def _wandb(run_dir: Path, *, mode: str, name: str, project: str, group: str | None,
           tags: Sequence[str], config: Mapping[str, Any] | None) -> tuple[Logger, str]:
    from torchrl.record.loggers.wandb import WandbLogger

    logger = WandbLogger(
        exp_name=name,
        offline=False,  # torchrl's offline=True forces WANDB_MODE for the whole process
        mode=mode,
        id=wandb_run_id(run_dir),
        save_dir=str(run_dir),
        project=project,
        group=group,
        tags=list(tags),
        config=dict(config or {}),
        log_env_packages=False,
        **wandb_console(mode),
    )
    return logger, f"W&B {mode}"


def _tensorboard(run_dir: Path, **_: Any) -> tuple[Logger, str]:
    from torchrl.record.loggers.tensorboard import TensorboardLogger

    return TensorboardLogger(exp_name="tensorboard", log_dir=str(run_dir)), "TensorBoard"


#: what ``logger.backends`` accepts besides CSV (always written), and the function that opens
#: each: a new backend is its function and one entry here (the preflight reads this dict)
BACKENDS = {"wandb": _wandb, "tensorboard": _tensorboard}


def wandb_console(mode: str) -> dict[str, Any]:
    """``wandb.init`` keywords for W&B's own console lines: none in offline mode (the run's
    first line already says where it writes; ``wandb sync`` uploads it, README "W&B"), W&B's
    usual ones online (the run's URL). ``WANDB_SILENT`` / ``WANDB_QUIET``, when set, decide."""
    if mode != "offline" or {"WANDB_SILENT", "WANDB_QUIET"} & set(os.environ):
        return {}
    import wandb

    return {"settings": wandb.Settings(silent=True)}


def shown_path(path: Path) -> str:
    """``path`` relative to the working directory when it is below it (``outputs/...``)."""
    try:
        return str(Path(path).resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def wandb_run_id(run_dir: Path) -> str:
    """The W&B run id of ``run_dir``: made once and kept in ``<run dir>/wandb/run_id``, so a
    resumed run (``resume=``, a requeued job) logs into the same W&B run."""
    path = run_dir / "wandb" / "run_id"
    if path.is_file():
        return path.read_text().strip()
    import uuid

    run_id = uuid.uuid4().hex[:8]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(run_id + "\n")
    return run_id


def trim_csv(scalars: Path, frame: int) -> None:
    """Drop the rows after ``frame`` from every ``step,value`` CSV under ``scalars`` (written
    by an attempt that died after its last checkpoint), so the resumed run appends to one
    monotonic frame axis. Each file is rewritten atomically."""
    if not scalars.is_dir():
        return
    for path in scalars.rglob("*.csv"):
        lines = path.read_text().splitlines(keepends=True)
        kept = [line for line in lines if _step(line) is None or _step(line) <= frame]
        if len(kept) != len(lines):
            tmp = path.with_suffix(".tmp")
            tmp.write_text("".join(kept))
            os.replace(tmp, path)


def _step(line: str) -> float | None:
    try:
        return float(line.split(",", 1)[0])
    except ValueError:
        return None
