"""Where each collected batch's wall time goes: the ``perf/<phase>_s`` metrics.

Seconds per collected batch, each phase logged on the batches where it ran (docs/benchmarks.md,
"Where a batch's time goes"):

    collect         the collector's next batch (the first batch: the workers' start-up too)
    reward_compute  the intrinsic rewards and their mix on the batch (``RewardModule.apply``)
    sample          replay learners: the buffer's draws (HER's relabelling)
    recompute       replay learners: the rewards recomputed on each sample
    reward_train    the reward networks' update (PPO: on the batch; replay: on samples or the batch);
                    with PPO's overlap_reward_train, the wait for it after the batch arrived
                    (its own seconds: ``perf/reward_train_overlap_s``, not a phase)
    policy_update   the algorithm's own update (PPO: GAE and its epochs; SAC, DDPG: their losses,
                    optimizer and target steps)
    evaluation      the deterministic policy's evaluation episodes (and their videos)
    checkpoint      the checkpoint (and a replay learner's buffer) written after the batch
    other           the rest: finiteness checks, the policy's weight sync to the workers, the
                    batch's metrics, logging, storing a batch in a replay buffer

An algorithm reports its own phases in ``update``'s metrics (a Timer's ``metrics()``); one
that reports none has its update counted in ``other``.

``perf/batch_s`` is the batch's wall time, from the previous batch's mark to this one's (the
first: from the start of the loop), and the phases and ``other`` sum to it. ``perf_counter``
only: no device syncs, so on a GPU the asynchronous work is counted where it is waited for.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Mapping

#: the phases of a batch in the order they run; with ``other`` they sum to ``perf/batch_s``
PHASES = ("collect", "reward_compute", "sample", "recompute", "reward_train", "policy_update",
          "evaluation", "checkpoint")


class Timer:
    """Seconds per named phase, logged as ``perf/<phase>_s``: ``with timer("collect"): ...``;
    a phase entered twice sums."""

    def __init__(self) -> None:
        self.seconds: dict[str, float] = {}

    @contextlib.contextmanager
    def __call__(self, phase: str):
        tic = time.perf_counter()
        try:
            yield
        finally:
            self.add(phase, time.perf_counter() - tic)

    def add(self, phase: str, seconds: float) -> None:
        """Count ``seconds`` to ``phase`` (a span timed elsewhere)."""
        self.seconds[phase] = self.seconds.get(phase, 0.0) + seconds

    def metrics(self) -> dict[str, float]:
        return {f"perf/{phase}_s": seconds for phase, seconds in self.seconds.items()}


def is_phase(key: str) -> bool:
    return key.startswith("perf/") and key.removeprefix("perf/").removesuffix("_s") in PHASES


def pop_phases(metrics: dict[str, float]) -> dict[str, float]:
    """The ``perf/<phase>_s`` entries of ``metrics`` (an algorithm's), taken out of it."""
    return {key: metrics.pop(key) for key in [key for key in metrics if is_phase(key)]}


def breakdown(batch_s: float, *timed: Mapping[str, float]) -> dict[str, float]:
    """A batch's ``perf/<phase>_s`` rows from its metrics (``timed``: the loop's and the
    algorithm's), with ``perf/batch_s`` and ``perf/other_s`` = ``batch_s`` less the phases."""
    rows = {key: value for metrics in timed for key, value in metrics.items() if is_phase(key)}
    return {**rows, "perf/other_s": batch_s - sum(rows.values()), "perf/batch_s": batch_s}
