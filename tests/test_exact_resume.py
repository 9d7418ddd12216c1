"""``collector.exact_resume``: a run resumed at a checkpoint trains on what the uninterrupted
run trains on, to the bit (each episode's start state and its batch's action sampling seeded by
the episode's index); without it, a resume makes another sample of the run."""

from __future__ import annotations

import pytest
import torch

from empower_rl import checkpoint
from empower_rl.train import run

from .conftest import TINY

# a checkpoint only where the stop falls (200), so PPO's reward training runs beside a collection
RUN = (*TINY, "env.backend=batched", "collector.total_frames=300", "evaluation.every_frames=100",
       "checkpoint_every_frames=null")


def weights(run_dir) -> dict[str, torch.Tensor]:
    """Every tensor the checkpoint holds: the algorithm's, the reward's, the random state."""
    saved = checkpoint.load(run_dir)
    out = {}
    for part in ("algorithm", "reward", "rng"):
        flat = saved[part] if isinstance(saved[part], dict) else {"": saved[part]}
        for key, value in flat.items():
            if isinstance(value, torch.Tensor):
                out[f"{part}.{key}"] = value
            elif isinstance(value, dict):
                out.update({f"{part}.{key}.{k}": v for k, v in value.items() if isinstance(v, torch.Tensor)})
    return out


def through_a_resume(make_cfg, tmp_path, *overrides: str) -> tuple[dict, dict]:
    """The same tiny run (3 batches) uninterrupted, and stopped after 2 then resumed: the
    checkpoints' tensors, and under ``"eval"`` each evaluation's call index (its start states:
    the evaluator seeds them by it; a tiny run's returns are all 0, so they say nothing)."""
    from empower_rl.evaluate import Evaluator

    whole, part, calls = tmp_path / "whole", tmp_path / "part", []
    score = Evaluator.__call__

    def recorded(self, policy):
        calls.append(self.calls)
        return score(self, policy)

    Evaluator.__call__ = recorded
    try:
        run(make_cfg(*RUN, *overrides), run_dir=whole)
        whole_calls, calls[:] = list(calls), []
        run(make_cfg(*RUN, *overrides, "collector.total_frames=200"), run_dir=part)
        run(make_cfg(*RUN, *overrides, f"resume={part}"), run_dir=part)
    finally:
        Evaluator.__call__ = score
    return {**weights(whole), "eval": whole_calls}, {**weights(part), "eval": list(calls)}


@pytest.mark.slow  # six tiny runs, ~60 s
def test_a_resumed_run_is_the_uninterrupted_run_with_exact_resume_and_another_sample_without(make_cfg, tmp_path):
    whole, resumed = through_a_resume(make_cfg, tmp_path / "exact", "collector.exact_resume=true")
    assert whole.keys() == resumed.keys()
    for key in whole:
        if isinstance(whole[key], torch.Tensor):
            assert torch.equal(whole[key], resumed[key]), key
    # the resumed run's evaluation at 300 plays the uninterrupted run's start states (its third
    # evaluation's), not its first again
    assert whole["eval"] == resumed["eval"] == [0, 1, 2]
    whole, resumed = through_a_resume(make_cfg, tmp_path / "today")  # the default: seeded anew at the resume
    assert any(isinstance(whole[k], torch.Tensor) and whole[k].is_floating_point()
               and not torch.equal(whole[k], resumed[k]) for k in whole)


def test_episode_seeds_give_each_env_and_episode_its_own_start_and_the_same_again():
    """Start states under ``episode_seeds``: different across envs and episodes (no stream
    shared by mistake), the same for the same (seed, env, episode), as a resumed env builds it."""
    from empower_rl.batched import BatchedEnv

    def starts(seed: int, steps_done: int = 0, episodes: int = 2) -> list[torch.Tensor]:
        env = BatchedEnv("EmpowerRL/FetchBox-v0", 3, max_episode_steps=5, episode_seeds=True, steps_done=steps_done)
        env.set_seed(seed)
        out = []
        for _ in range(episodes):
            out.append(env.reset().get("object_state").clone())
            for _ in range(5):
                env.step(env.full_action_spec.rand().update({"action": env.action_spec.zero()}))
        env.close()
        return out

    first, second = starts(0)
    assert len({tuple(row.tolist()) for row in torch.cat([first, second])}) == 6  # 3 envs x 2 episodes, all apart
    assert torch.equal(starts(0)[1], second)  # the same run again
    assert torch.equal(starts(0, steps_done=5, episodes=1)[0], second)  # built after one episode: its second
    assert not torch.equal(starts(1000)[0], first)  # another worker's seed


def test_scheduled_evaluations_count_the_uninterrupted_runs_not_a_stage_ends():
    from empower_rl.train import scheduled_evaluations

    # 100k schedule, 3,000-frame batches: at 102k, 201k, 300k, ...; a stage end at 252k is not one
    assert scheduled_evaluations(252_000, every=100_000, batch=3000) == 2
    assert scheduled_evaluations(750_000, every=100_000, batch=3000) == 7
    assert scheduled_evaluations(1_002_000, every=100_000, batch=3000) == 10
    assert scheduled_evaluations(0, every=100_000, batch=3000) == 0
    assert scheduled_evaluations(900, every=100, batch=300) == 3  # a batch passing several multiples: one
