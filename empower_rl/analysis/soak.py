"""Soak benchmark: does a long training run's memory grow? The resident memory of the whole
process tree (trainer, collector workers, their helpers), sampled while it trains.

A leak of a few MiB per batch is invisible in a 2-minute test and kills a 3-day run; the
slope over time is the number that tells them apart. It is fitted by least squares over the
second half of the samples taken since the run logged its first batch, so start-up (imports,
worker spawns) and warm-up (buffers filling, lazy allocations) do not count as growth.

    python -m empower_rl.analysis.soak --minutes 30 -- experiment=smoke reward=icm
    python -m empower_rl.analysis.soak --minutes 30 --root soak/ -- algorithm=sac env=fetch_sphere

Everything after ``--`` goes to ``train.py``. The run gets its own directory
(``<root>/run``; ``--root`` defaults to a temporary directory, removed afterwards), lasts
the whole soak (``collector.total_frames`` is raised unless given) and is stopped with
SIGTERM at the end, the way a scheduler stops it (it saves a checkpoint at the next
batch). With ``--root`` the samples are also written to ``<root>/soak.csv`` and the run's output to ``<root>/train.out``.

RSS is summed over the processes, so pages they share (torch's libraries, shared-memory
weights) count once per process: the level overstates the memory in use, the slope does not.
Uses psutil when it is installed, else reads ``/proc`` (Linux).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

MIB = 2**20
LONG_RUN = "collector.total_frames=1000000000"  # outlasts any soak


@dataclass
class Sample:
    seconds: float
    frames: int | None
    processes: int
    rss_mib: float


def tree_rss(pid: int) -> tuple[int, int]:
    """(bytes resident, number of processes) of ``pid`` and all its descendants."""
    try:
        import psutil
    except ImportError:
        return _proc_tree_rss(pid)
    try:
        root = psutil.Process(pid)
        procs = [root, *root.children(recursive=True)]
    except psutil.NoSuchProcess:
        return 0, 0
    total = 0
    for proc in procs:
        try:
            total += proc.memory_info().rss
        except psutil.NoSuchProcess:  # exited between the listing and the read
            continue
    return total, len(procs)


def _proc_tree_rss(pid: int) -> tuple[int, int]:
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])  # the command name may hold spaces and ")"
        children.setdefault(ppid, []).append(int(entry))
    page = os.sysconf("SC_PAGE_SIZE")
    total, count, todo = 0, 0, [pid]
    while todo:
        current = todo.pop()
        try:
            total += int(Path(f"/proc/{current}/statm").read_text().split()[1]) * page
        except (OSError, IndexError, ValueError):
            continue  # exited meanwhile
        count += 1
        todo.extend(children.get(current, []))
    return total, count


def frames_done(run_dir: Path) -> int | None:
    """The frame count the run last logged (its ``perf/frames_per_s`` CSV), if any yet."""
    path = run_dir / "csv" / "scalars" / "perf" / "frames_per_s.csv"
    try:
        rows = path.read_text().split()
    except OSError:
        return None
    return int(rows[-1].split(",")[0]) if rows else None


def training_samples(samples: list[Sample]) -> list[Sample]:
    """The samples taken since the run logged its first batch: its frame count moved from
    where it started (None for a fresh run, the checkpoint's frame for a resumed one)."""
    first = samples[0].frames if samples else None
    start = next((i for i, s in enumerate(samples) if s.frames is not None and s.frames != first), None)
    return samples[start:] if start is not None else []


def fit_window(samples: list[Sample]) -> list[Sample]:
    """The samples the slope is fitted on: the second half of those taken since the run
    logged its first batch (all of them when it has not yet): start-up and warm-up left out."""
    training = training_samples(samples) or samples
    return training[len(training) // 2:]


def slope_mib_per_hour(samples: list[Sample]) -> float | None:
    """Least-squares slope of RSS over time on :func:`fit_window` (None: under 3 samples)."""
    window = fit_window(samples)
    if len(window) < 3:
        return None
    n = len(window)
    mean_t = sum(s.seconds for s in window) / n
    mean_m = sum(s.rss_mib for s in window) / n
    var = sum((s.seconds - mean_t) ** 2 for s in window)
    cov = sum((s.seconds - mean_t) * (s.rss_mib - mean_m) for s in window)
    return cov / var * 3600 if var else None


def run_dir_of(overrides: list[str], root: Path) -> Path:
    """The run's directory: the overrides' ``hydra.run.dir`` (an existing run continues
    there), else ``<root>/run``."""
    given = [o.split("=", 1)[1] for o in overrides if o.split("=", 1)[0] == "hydra.run.dir"]
    return Path(given[-1]).expanduser() if given else root / "run"


def train_command(overrides: list[str], run_dir: Path) -> list[str]:
    """``python train.py`` with ``overrides``; a run dir, a long budget and no progress bar
    unless the overrides set them."""
    keys = {o.split("=", 1)[0].lstrip("+~") for o in overrides}
    extra = [f"hydra.run.dir={run_dir}"] if "hydra.run.dir" not in keys else []
    extra += [LONG_RUN] if "collector.total_frames" not in keys else []
    extra += ["progress=false"] if "progress" not in keys else []
    return [sys.executable, "-m", "empower_rl", *overrides, *extra]  # train.py's app, from a wheel too


STARTUP_S = 600.0  # the most the soak waits for the run's first batch
STOPPED = 128 + signal.SIGTERM  # the run's exit status after a stop signal (errors.Stopped)


def stop(proc: subprocess.Popen, *, grace_s: float = 120.0) -> int:
    """SIGTERM to the trainer (it stops at the next batch with a checkpoint and shuts its
    workers down: empower_rl.stopping), then SIGKILL to its process group if it does not exit
    within ``grace_s``."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            return proc.wait(timeout=grace_s)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
    return proc.wait()


def table(samples: list[Sample], rows: int = 24) -> str:
    """At most ``rows`` samples, evenly spaced, the last one included."""
    step = max(1, -(-len(samples) // rows))
    shown = samples[::step] + ([samples[-1]] if (len(samples) - 1) % step else [])
    lines = [f"{'time_s':>8} {'frames':>10} {'procs':>6} {'rss_mib':>9}"]
    for s in shown:
        frames = "-" if s.frames is None else str(s.frames)
        lines.append(f"{s.seconds:8.0f} {frames:>10} {s.processes:6d} {s.rss_mib:9.1f}")
    return "\n".join(lines)


def _interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


def soak(overrides: list[str], *, minutes: float, every: float, root: Path) -> tuple[list[Sample], int]:
    """Run ``train.py`` for ``minutes``, sampling the tree's RSS every ``every`` seconds;
    return the samples and the run's exit status (143: stopped by the soak's SIGTERM)."""
    run_dir = run_dir_of(overrides, root)
    samples: list[Sample] = []
    with open(root / "train.out", "w") as out:
        proc = subprocess.Popen(train_command(overrides, run_dir), stdout=out, stderr=subprocess.STDOUT,
                                start_new_session=True)  # Ctrl-C here reaches the soak, not the run
        # SIGTERM stops the soak as Ctrl-C does (a background job ignores SIGINT): the run is
        # stopped too, never left training on its own in its directory
        previous = signal.signal(signal.SIGTERM, _interrupt)
        start, initial, trained_since = time.monotonic(), frames_done(run_dir), None
        try:  # ``minutes`` of training, counted from the first batch (start-up is not the soak)
            while proc.poll() is None:
                elapsed = time.monotonic() - start
                if trained_since is None and elapsed > STARTUP_S:
                    print(f"\nsoak: no batch logged within {STARTUP_S:.0f} s; stopping", file=sys.stderr)
                    break
                if trained_since is not None and elapsed - trained_since >= minutes * 60:
                    break
                rss, count = tree_rss(proc.pid)
                if count:
                    samples.append(Sample(elapsed, frames_done(run_dir), count, rss / MIB))
                    if trained_since is None and samples[-1].frames not in (None, initial):
                        trained_since = elapsed
                    frames = samples[-1].frames
                    trained = 0.0 if trained_since is None else elapsed - trained_since
                    print(f"\rsoak: trained {trained:6.0f}/{minutes * 60:.0f} s  rss {rss / MIB:8.1f} MiB  "
                          f"{count} processes  frame {'-' if frames is None else frames}   ",
                          end="", file=sys.stderr, flush=True)
                time.sleep(max(0.0, every - (time.monotonic() - start - elapsed)))
        except KeyboardInterrupt:
            print("\nsoak: interrupted; stopping the run", file=sys.stderr)
        finally:
            signal.signal(signal.SIGTERM, previous)
            status = stop(proc)
            print(file=sys.stderr)
    return samples, status


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    ours, overrides = (argv[: argv.index("--")], argv[argv.index("--") + 1:]) if "--" in argv else (argv, [])
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--minutes", type=float, required=True, help="how long the run trains, from its first batch")
    parser.add_argument("--every", type=float, default=5.0, help="seconds between samples (default 5)")
    parser.add_argument("--root", type=Path, default=None,
                        help="directory for the run, its output and soak.csv (default: a temporary one, removed)")
    args = parser.parse_args(ours)
    root = args.root or Path(tempfile.mkdtemp(prefix="soak-"))
    root.mkdir(parents=True, exist_ok=True)
    print(f"soak: {args.minutes:g} min of train.py {' '.join(overrides)}, RSS of the process tree every "
          f"{args.every:g} s, run dir {run_dir_of(overrides, root)}")
    try:
        samples, status = soak(overrides, minutes=args.minutes, every=args.every, root=root)
        if not samples:
            print("soak: no samples (the run ended at once); its output:\n" + (root / "train.out").read_text()[-3000:])
            return 1
        print(table(samples))
        slope = slope_mib_per_hour(samples)
        window = fit_window(samples)
        print(f"slope: {'n/a' if slope is None else f'{slope:+.1f}'} MiB/hour (least squares over the second "
              f"half of the samples since the first batch: {len(window)} samples, "
              f"{window[0].seconds:.0f}-{window[-1].seconds:.0f} s)")
        last = next((s.frames for s in reversed(samples) if s.frames is not None), None)
        print(f"run: exit status {status} after frame {last if last is not None else '-'}"
              + (" (stopped by the soak)" if status == STOPPED else " (it ended before the soak did)"))
        if status not in (0, STOPPED):
            print("run output, last lines:\n" + "\n".join((root / "train.out").read_text().splitlines()[-10:]))
        if args.root:
            (root / "soak.csv").write_text("seconds,frames,processes,rss_mib\n" + "".join(
                f"{s.seconds:.1f},{'' if s.frames is None else s.frames},{s.processes},{s.rss_mib:.1f}\n"
                for s in samples))
        return 0
    finally:
        if args.root is None:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
