"""The options the Empowerment+ICM screening compares (issue 26, docs/results/screen_box.md):
a self-calibrated switch threshold, centred and forgetting normalization, staggered episode
clocks, the critic reading the object's change, and the per-batch readouts they are judged by."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from tensordict import TensorDict

from empower_rl.diagnostics import auc, manipulation_metrics
from empower_rl.moments import RunningMoments
from empower_rl.rewards.mix import RewardMix

ADAPTIVE = {"icm": "icm", "empowerment": "empowerment", "average": "batch"}


def batch_of(icm: torch.Tensor, empowerment: torch.Tensor | None = None) -> TensorDict:
    emp = torch.ones_like(icm) if empowerment is None else empowerment
    return TensorDict({"next": {"reward": torch.zeros(*icm.shape, 1),
                                "intrinsic": {"icm": icm, "empowerment": emp}}}, icm.shape)


def test_a_window_makes_the_moments_forget_what_the_pooled_ones_keep():
    pooled, window = RunningMoments(center=False), RunningMoments(center=False, window=500)
    for scale in [100.0] * 20 + [1.0] * 20:  # 20 batches of std 100, then 20 of std 1
        x = scale * torch.randn(500)
        pooled.update(x)
        window.update(x)
    assert float(pooled.std) > 50  # still set by the early outliers (the paper's reading, as read here)
    # each update of 500 weighs half: 20 batches later the first ones weigh 2^-20 (var 1e4 -> 0.01)
    assert float(window.std) < 1.2
    assert float(window.rms.count) == 500


def test_a_centred_mix_subtracts_the_running_mean():
    mix = RewardMix(("icm",), beta=1.0, norm_center=True)
    mix.update_stats = True
    raw = torch.tensor([[1.0, 3.0], [5.0, 7.0]])
    td = TensorDict({"next": {"reward": torch.zeros(2, 2, 1), "intrinsic": {"icm": raw}}}, [2, 2])
    mix(td)
    torch.testing.assert_close(td["next", "intrinsic", "icm_norm"], (raw - raw.mean()) / raw.std(), atol=1e-6, rtol=1e-5)


def test_the_calibrated_threshold_is_factor_times_the_second_half_of_the_first_batches():
    mix = RewardMix(("icm", "empowerment"), normalize=False, adaptive={**ADAPTIVE, "calibrate": 4, "factor": 3.0})
    assert mix.threshold is None
    # a checkpoint during calibration is written: checkpoints refuse non-finite state
    assert all(torch.isfinite(v).all() for v in mix.state_dict().values())
    levels = [0.5, 0.4, 0.01, 0.03]  # the first half (an untrained model's) is skipped
    for level in levels:
        mix.update_stats = True
        td = mix(batch_of(torch.full((2, 5), level)))
        # ICM alone until the threshold is known (the batch that completes it uses it)
        if level != levels[-1]:
            assert torch.all(td["next", "intrinsic", "w_icm"] == 1.0)
    assert mix.threshold == pytest.approx(3.0 * 0.02)
    # a replay sample (no update_stats) neither counts nor changes it; the switch uses it
    mix.update_stats = False
    td = mix(batch_of(torch.full((2, 5), 0.1)))
    assert mix.threshold == pytest.approx(0.06) and float(td["next", "intrinsic", "w_icm"].max()) < 1e-3
    # a checkpoint carries it
    fresh = RewardMix(("icm", "empowerment"), normalize=False, adaptive={**ADAPTIVE, "calibrate": 4, "factor": 3.0})
    fresh.load_state_dict(mix.state_dict())
    assert fresh.threshold == pytest.approx(0.06)


def test_the_constant_threshold_is_unchanged_without_calibrate():
    mix = RewardMix(("icm", "empowerment"), normalize=False, adaptive=ADAPTIVE)
    assert mix.threshold == 0.12 and "calib" not in mix.state_dict()


def test_stagger_starts_the_episode_clocks_apart_reproducibly():
    from empower_rl.batched import BatchedEnv

    def first_done_steps(stagger: bool, seed: int) -> np.ndarray:
        env = BatchedEnv("EmpowerRL/FetchBox-v0", 6, max_episode_steps=10, stagger=stagger)
        try:
            env.set_seed(seed)
            td = env.reset()
            steps = np.full(6, -1)
            for t in range(10):
                td = env.step(td.set("action", torch.zeros(6, 4)))
                done = td["next", "truncated"].reshape(-1).numpy()
                steps[(steps < 0) & done] = t + 1
                td = env.reset(td["next"].set("_reset", td["next", "done"]).select("_reset"))
            return steps
        finally:
            env.close()

    lockstep = first_done_steps(False, 0)
    assert np.all(lockstep == 10)
    staggered = first_done_steps(True, 0)
    assert np.all((staggered >= 1) & (staggered <= 10)) and len(set(staggered.tolist())) > 1
    assert np.array_equal(staggered, first_done_steps(True, 0))


def test_stagger_on_the_gymnasium_backend_is_refused_in_one_line(make_cfg):
    from empower_rl.config import ConfigError, validate

    with pytest.raises(ConfigError, match=r"^collector.stagger=true: needs env.backend=batched \(env.backend=gymnasium\)$"):
        validate(make_cfg("collector.stagger=true", "env.backend=gymnasium"))


def test_the_critic_reading_the_object_change_sees_the_difference():
    from functools import partial

    from torchrl.data import Bounded, Composite, Unbounded

    from empower_rl.bounds import JSDBound
    from empower_rl.rewards.empowerment import EmpowermentReward

    spec = Composite(observation=Unbounded((5,)), object_state=Unbounded((3,)))
    emp = EmpowermentReward(observation_spec=spec, action_spec=Bounded(-1, 1, (2,)), bound=partial(JSDBound),
                            object_change=True)
    td = TensorDict({"observation": torch.randn(4, 5), "object_state": torch.randn(4, 3), "action": torch.rand(4, 2),
                     "next": {"object_state": torch.randn(4, 3)}}, [4])
    _, y, _ = emp._xyz(td)
    torch.testing.assert_close(y, td["next", "object_state"] - td["object_state"])


def test_batch_readouts_say_whether_a_reward_pays_for_moving_the_object():
    state = torch.zeros(2, 4, 15)
    nxt = state.clone()
    nxt[0, :2, 0] = 0.01  # env 0 moves the object at its first two steps
    moved_pays = torch.tensor([[1.0, 2.0, 0.0, 0.0], [0.0, 0.1, 0.0, 0.2]])
    td = TensorDict({"object_state": state, "next": {"object_state": nxt, "intrinsic": {
        "icm": moved_pays, "icm_norm": moved_pays, "empowerment": -moved_pays,
        "w_icm": torch.tensor([[0.2, 0.9, 0.9, 0.9], [0.2, 0.9, 0.9, 0.9]])}}}, [2, 4])
    out = manipulation_metrics(td)
    assert out["train/object_moved_fraction"] == 0.25
    assert out["train/auc_moved/icm"] == 1.0 and out["train/auc_moved/empowerment"] == 0.0
    assert "train/auc_moved/icm_norm" not in out
    assert out["train/empowerment_share"] == 0.25
    assert auc(torch.tensor([1.0]), torch.tensor([1.0])) == 0.5


def test_a_replayed_critic_trains_as_many_steps_on_its_last_transitions():
    from functools import partial

    from torchrl.data import Bounded, Composite, Unbounded

    from empower_rl.bounds import JSDBound
    from empower_rl.rewards.empowerment import EmpowermentReward

    spec = Composite(observation=Unbounded((5,)), object_state=Unbounded((3,)))

    def batch(n: int, fill: float) -> TensorDict:
        return TensorDict({"observation": torch.full((n, 5), fill), "object_state": torch.randn(n, 3),
                           "action": torch.rand(n, 2), "next": {"object_state": torch.randn(n, 3)}}, [n])

    emp = EmpowermentReward(observation_spec=spec, action_spec=Bounded(-1, 1, (2,)), bound=partial(JSDBound, hidden=(8,)),
                            minibatch_size=10, epochs=2, replay_frames=50)
    seen = []
    loss = emp.loss
    emp.loss = lambda td: (seen.append(td.get("observation")[:, 0].clone()), loss(td))[1]
    for fill in range(4):  # 4 batches of 30: the buffer keeps the last 50 transitions
        seen.clear()
        emp.update(batch(30, float(fill)))
        assert len(seen) == 2 * 3  # epochs x minibatches of the batch, as without replay
    drawn = torch.cat(seen)
    assert set(drawn.tolist()) <= {2.0, 3.0} and (drawn == 2.0).any()  # the last 50 only, older ones too
    assert len(emp._replay) == 50


def test_the_default_job_is_the_screens_best_arm_and_the_papers_reading_is_one_override_away(make_cfg):
    """issue 26: the default moved to preset=cal_batch_critic (docs/results/screen_box.md);
    reward=empowerment_icm_paper and preset=paper are the paper's method as it reads, and every
    screened preset composes as it did when it was measured (they build on the paper's reading)."""
    from omegaconf import OmegaConf

    def run_settings(*overrides):
        cfg = make_cfg(*overrides)
        return OmegaConf.to_container(OmegaConf.masked_copy(cfg, ["reward", "algorithm", "collector", "env", "bound"]))

    assert run_settings() == run_settings("preset=cal_batch_critic")
    paper = run_settings("reward=empowerment_icm_paper")
    assert paper == run_settings("preset=paper")
    assert paper["reward"]["adaptive"] == {"icm": "icm", "empowerment": "empowerment", "threshold": 0.12,
                                               "slope": 200.0, "average": "step", "calibrate": None, "factor": 4.0}
    emp = paper["reward"]["components"]["empowerment"]
    assert (emp["epochs"], emp["negatives"], emp["lr"]) == (1, 1, 3.0e-4)
    # the preset chain still starts from the paper's reading: cal_batch is paper + calibration + batch
    cal_batch = run_settings("preset=cal_batch")
    assert cal_batch["reward"]["components"] == paper["reward"]["components"]
    assert cal_batch["reward"]["adaptive"] == paper["reward"]["adaptive"] | {"average": "batch", "calibrate": 20}
