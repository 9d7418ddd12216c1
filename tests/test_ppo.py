"""PPO's policy parameterizations, its input normalizer, and the manipulation diagnostics."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, Unbounded

from empower_rl.algorithms.ppo import PPO
from empower_rl.analysis.plot import DIAGNOSTICS
from empower_rl.diagnostics import manipulation_metrics

OBS, ACT = 6, 3


def make_ppo(**kwargs) -> PPO:
    return PPO(observation_spec=Composite(observation=Unbounded((OBS,))),
               action_spec=Bounded(-1.0, 1.0, (ACT,)), minibatch_size=64, epochs=2, **kwargs)


def batch(ppo: PPO, *, envs: int = 4, steps: int = 16, mean: float = 0.0, std: float = 1.0) -> TensorDict:
    """A collected-looking batch ``[envs, steps]``: observations, the policy's actions, rewards."""
    obs = mean + std * torch.randn(envs, steps, OBS)
    td = TensorDict({"observation": obs,
                     "next": {"observation": mean + std * torch.randn(envs, steps, OBS),
                              "reward": torch.randn(envs, steps, 1),
                              "done": torch.zeros(envs, steps, 1, dtype=torch.bool),
                              "terminated": torch.zeros(envs, steps, 1, dtype=torch.bool)}},
                    [envs, steps])
    with torch.no_grad():
        ppo.policy(td)
    return td


def test_param_scale_is_one_learned_value_per_action_dim_whatever_the_state():
    torch.manual_seed(0)
    ppo = make_ppo(scale="param", scale_init=0.5)
    td = batch(ppo)
    scale = td.get("scale")
    assert torch.allclose(scale, torch.full_like(scale, 0.5))
    ppo.update(td)  # the scale is trained: it moves away from its initial value
    after = batch(ppo).get("scale")
    assert not torch.allclose(after, scale)
    assert torch.allclose(after, after[0, 0].expand_as(after))  # still the same in every state


def test_state_scale_depends_on_the_state():
    torch.manual_seed(0)
    scale = batch(make_ppo(scale="state")).get("scale")
    assert scale.std(dim=(0, 1)).min() > 0


def test_unknown_scale_is_refused_with_the_key():
    with pytest.raises(ValueError, match="^scale=wide: choose one of state, param$"):  # its Literal's choices
        make_ppo(scale="wide")


def test_obs_norm_learns_the_input_moments_after_the_update_and_both_networks_read_them():
    torch.manual_seed(0)
    ppo = make_ppo(scale="param", obs_norm=True)
    td = batch(ppo, mean=7.0, std=3.0)
    before = ppo.critic(td.clone()).get("state_value")
    ppo.update(td)
    norm = ppo.input_norm.norms["observation"]
    mean, std = norm.mean, norm.std
    assert torch.allclose(mean, torch.full((OBS,), 7.0), atol=0.6)
    assert torch.allclose(std, torch.full((OBS,), 3.0), atol=0.6)
    # the loss trains the same normalizer the collector's policy carries (one set of stats)
    counts = [v for k, v in ppo.loss.actor_network_params.flatten_keys().items() if k.endswith("count")]
    assert counts and all(float(c) == td.numel() for c in counts)
    normed = ppo.input_norm(td.clone()).get("observation_norm")
    assert normed.mean().abs() < 0.2 and (normed.std() - 1).abs() < 0.2
    assert not torch.allclose(ppo.critic(td.clone()).get("state_value"), before)


def test_update_reports_scale_and_saturation():
    torch.manual_seed(0)
    ppo = make_ppo(scale="param", scale_init=1.0)
    metrics = ppo.update(batch(ppo))
    assert math.isclose(metrics["train/action_scale"], 1.0, rel_tol=1e-6)
    assert 0.0 <= metrics["train/action_saturated"] < 0.5


def test_manipulation_metrics_count_contact_grasp_lift_and_tipping():
    # 2 envs x 4 steps; env 0 grasps and lifts an upright object, env 1 knocks it over and lifts it
    contact = torch.tensor([[0, 1, 1, 1], [1, 1, 0, 0]], dtype=torch.bool)
    grasp = torch.tensor([[0, 0, 1, 1], [0, 0, 0, 0]], dtype=torch.bool)
    height = torch.tensor([[0.0, 0.0, 0.02, 0.05], [0.0, 0.0, 0.0, 0.03]])
    tilt = torch.tensor([[0.0, 0.0, 0.1, 0.1], [0.0, 1.5, 1.5, 1.5]])
    pos = torch.zeros(2, 5, 12)
    pos[0, 3:, 2] = torch.tensor([0.02, 0.05])
    pos[1, 2:, 0] = 0.01  # moved 1 cm in step 1
    td = TensorDict({"object_state": pos[:, :4],
                     "next": {"object_state": pos[:, 1:], "contact": contact, "grasp": grasp,
                              "object_height": height, "tilt": tilt,
                              "intrinsic": {"empowerment": height, "w_icm": 1 - tilt / 2}}}, [2, 4])
    m = manipulation_metrics(td)
    assert m["train/contact_fraction"] == pytest.approx(5 / 8)
    assert m["train/grasp_fraction"] == pytest.approx(2 / 8)
    assert m["train/object_moved_fraction"] == pytest.approx(3 / 8)
    assert m["train/lifted_fraction"] == pytest.approx(3 / 8)
    assert m["train/object_height_max"] == pytest.approx((0.05 + 0.03) / 2)
    assert m["train/tipped_fraction"] == pytest.approx(3 / 8)
    assert m["train/lift_tipped_fraction"] == pytest.approx(1 / 3)
    assert m["train/empowerment_share"] == pytest.approx(3 / 8)  # w_icm < 0.5 where tilt > 1
    # the figure tables read these names: they are the ones logged (PPO logs the entropy, the
    # reward pipeline's update the threshold)
    assert set(DIAGNOSTICS) - {"train/entropy", "reward/threshold", "reward/extrinsic"} <= set(m)


def test_manipulation_metrics_skip_what_the_env_does_not_emit():
    td = TensorDict({"next": {"reward": torch.zeros(3, 1)}}, [3])
    assert manipulation_metrics(td) == {}


def test_policy_head_gain_starts_the_mean_action_near_zero_in_every_state():
    torch.manual_seed(0)
    small = batch(make_ppo(scale="param", policy_head_gain=0.01), std=3.0).get("loc")
    default = batch(make_ppo(scale="param"), std=3.0).get("loc")
    assert small.abs().max() < 0.05
    assert default.abs().max() > 0.2
