"""The intrinsic-reward contract every reward passes, and properties of each reward."""

from __future__ import annotations

import functools

import pytest
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import Compose, DoubleToFloat, ParallelEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from empower_rl.build import build
from empower_rl.config import group_options
from empower_rl.envs import make_env, make_task
from empower_rl.rewards import RewardError, RewardMix, make_reward
from empower_rl.rewards.disagreement import DisagreementReward
from empower_rl.rewards.icm import ICMReward
from empower_rl.rewards.rnd import RNDReward

from .conftest import CONF

ENV_CFG = OmegaConf.to_container(OmegaConf.load(CONF / "env" / "fetch_pick_place.yaml"))


def discovered_components() -> list[tuple[str, str, str | None]]:
    """``(reward option, component, bound option)``: every component of conf/reward once (from
    the file with the fewest components), with every bound when its class reads one
    (``reads_bound``), else the config's default (None)."""
    from hydra import compose, initialize_config_dir
    from hydra.utils import get_class

    cases: dict[str, list] = {}
    with initialize_config_dir(str(CONF), version_base="1.3"):
        rewards = [compose("config", overrides=[f"reward={r}"]).reward for r in group_options("reward")]
    for option, reward in sorted(zip(group_options("reward"), rewards), key=lambda p: len(p[1].components or {})):
        for name, node in (reward.components or {}).items():
            bounds = group_options("bound") if get_class(node._target_).reads_bound else [None]
            cases.setdefault(name, [(option, name, b) for b in bounds])
    return [case for name in sorted(cases) for case in cases[name]]


COMPONENTS = discovered_components()  # every component under the contract


def component(make_cfg, reward: str, name: str, bound: str | None, env):
    cfg = make_cfg(f"reward={reward}", *([f"bound={bound}"] if bound else []))
    pipeline = build(cfg.reward, observation_spec=env.observation_spec, action_spec=env.action_spec)
    (comp,) = [c for c in pipeline.components if c.name == name]
    return comp, cfg


def train_a_little(comp, td, steps=3):
    for _ in range(steps):
        comp.update(td)


@pytest.fixture(scope="module")
def env():
    e = make_env(ENV_CFG, num_envs=2, seed=0)
    yield e
    e.close(raise_if_closed=False)


@pytest.mark.slow
@pytest.mark.parametrize("reward,name,bound", COMPONENTS, ids=lambda x: x or "-")
def test_contract(make_cfg, env, reward, name, bound):
    from empower_rl.rewards.diayn import skill_primer, with_skills

    env_cfg, skills = with_skills(ENV_CFG, OmegaConf.to_container(make_cfg(f"reward={reward}").reward))
    if skills:  # a skill reward: the env as the run builds it, with the skill primer
        env = make_env(env_cfg, num_envs=2, seed=0)
    comp, cfg = component(make_cfg, reward, name, bound, env)
    key = ("next", "intrinsic", comp.name)

    # the env path (_step), attached last to an env stepped in this process
    attached = TransformedEnv(make_env(env_cfg, num_envs=2, seed=1), comp)
    check_env_specs(attached)
    rollout = attached.rollout(20, break_when_any_done=False)
    via_env = rollout.get(key)
    assert via_env.shape == rollout.shape and torch.isfinite(via_env).all()

    # the batch path (forward) on the same transitions and networks gives the same values
    comp.eval()
    via_batch = comp(rollout.exclude(key).clone()).get(key)
    torch.testing.assert_close(via_batch, via_env)

    # and on a ParallelEnv-batched env (a transform belongs to one env: a second instance)
    parallel = TransformedEnv(
        ParallelEnv(2, functools.partial(make_task, ENV_CFG["task"])),
        Compose(DoubleToFloat(), *([skill_primer(comp.skills)] if skills else []),
                component(make_cfg, reward, name, bound, env)[0]),
    )
    try:
        check_env_specs(parallel)
    finally:
        parallel.close()
        attached.close()

    # training changes the networks; state_dict round-trips networks, statistics, optimizer
    train_a_little(comp, rollout)
    twin, _ = component(make_cfg, reward, name, bound, env)
    twin.load_state_dict(comp.state_dict())
    torch.testing.assert_close(twin(rollout.clone()).get(key), comp(rollout.clone()).get(key))
    assert twin.optimizer().state_dict()["state"].keys() == comp.optimizer().state_dict()["state"].keys()


def test_mix_writes_the_contract_keys_and_is_idempotent():
    mix = RewardMix(("icm",), beta=0.01)
    td = TensorDict({"next": {"reward": torch.ones(3, 4, 1),
                              "intrinsic": {"icm": torch.full((3, 4), 2.0)}}}, [3, 4])
    mix(td)
    assert torch.equal(td["next", "extrinsic_reward"], torch.ones(3, 4, 1))
    once = td["next", "reward"].clone()
    mix(td)  # a replay sample mixed again keeps r^e, not r^e + beta r^i
    torch.testing.assert_close(td["next", "reward"], once)
    torch.testing.assert_close(once, 1 + 0.01 * td["next", "intrinsic_reward"])


def test_normalization_divides_by_the_running_std_over_envs_and_time():
    mix = RewardMix(("icm",), beta=1.0)
    mix.update_stats = True
    raw = torch.tensor([[1.0, 3.0], [5.0, 7.0]])  # [envs, T]
    td = TensorDict({"next": {"reward": torch.zeros(2, 2, 1), "intrinsic": {"icm": raw}}}, [2, 2])
    mix(td)
    torch.testing.assert_close(td["next", "intrinsic", "icm_norm"], raw / raw.std(), atol=1e-6, rtol=1e-5)


def test_adaptive_weight_follows_the_env_averaged_icm_reward_per_step():
    mix = RewardMix(("icm", "empowerment"), adaptive={"icm": "icm", "empowerment": "empowerment",
                                                      "threshold": 0.12, "slope": 200.0}, normalize=False)
    icm = torch.tensor([[0.0, 0.2], [0.1, 0.4]])  # [envs, T]: step means 0.05 and 0.3
    td = TensorDict({"next": {"reward": torch.zeros(2, 2, 1),
                              "intrinsic": {"icm": icm, "empowerment": torch.ones(2, 2)}}}, [2, 2])
    mix(td)
    w = td["next", "intrinsic", "w_icm"]
    expected = 0.5 * (1 - torch.tanh(200 * (torch.tensor([0.05, 0.3]) - 0.12)))
    torch.testing.assert_close(w, expected.expand(2, 2))
    assert w[0, 0] > 0.99 and w[0, 1] < 0.01  # little interaction: ICM; a lot: empowerment
    torch.testing.assert_close(td["next", "intrinsic_reward"].squeeze(-1), w * icm + (1 - w) * 1.0)


def test_adaptive_weight_averaged_over_the_batch_is_one_phase_for_every_step():
    """``average: batch``: one weight for the whole collected batch (its mean ICM, 0.175 here),
    where ``step`` switched at the second step only."""
    mix = RewardMix(("icm", "empowerment"), adaptive={"icm": "icm", "empowerment": "empowerment",
                                                      "average": "batch"}, normalize=False)
    icm = torch.tensor([[0.0, 0.2], [0.1, 0.4]])
    td = TensorDict({"next": {"reward": torch.zeros(2, 2, 1),
                              "intrinsic": {"icm": icm, "empowerment": torch.ones(2, 2)}}}, [2, 2])
    mix(td)
    expected = 0.5 * (1 - torch.tanh(torch.tensor(200 * (0.175 - 0.12))))
    torch.testing.assert_close(td["next", "intrinsic", "w_icm"], expected.expand(2, 2))
    flat = TensorDict({"next": {"reward": torch.zeros(4, 1),  # a replay sample: both averages agree
                                "intrinsic": {"icm": icm.reshape(4), "empowerment": torch.ones(4)}}}, [4])
    torch.testing.assert_close(mix(flat)["next", "intrinsic", "w_icm"], expected.expand(4))
    with pytest.raises(ValueError, match="^adaptive.average=env: choose one of step, batch$"):
        RewardMix(("icm", "empowerment"), adaptive={"icm": "icm", "empowerment": "empowerment", "average": "env"})


def test_a_constructor_refuses_what_its_parameter_hints_refuse():
    """The rule the preflight reads off a parameter's hint is the one a direct call meets."""
    spec = Composite(object_state=Unbounded((5,)))
    with pytest.raises(ValueError, match="^members=1: must be a number of members >= 2$"):
        DisagreementReward(observation_spec=spec, action_spec=Unbounded((2,)), members=1)


def synthetic(n=512, moves=True, seed=0):
    """Transitions of a TanhNormal policy (as PPO's records them) whose next object state
    depends on the action (``moves``) or not."""
    from torchrl.modules import TanhNormal

    g = torch.Generator().manual_seed(seed)
    obj = torch.randn(n, 3, generator=g)
    obs = torch.cat([obj, torch.randn(n, 3, generator=g)], -1)  # the state includes the object
    loc, scale = 0.5 * torch.tanh(obs[:, 3:5]), torch.full((n, 2), 0.4)
    dist = TanhNormal(loc, scale, low=-1.0, high=1.0)
    torch.manual_seed(seed)
    action = dist.sample()
    noise = 0.05 * torch.randn(n, 3, generator=g)
    nxt = obj + (torch.cat([action, action[:, :1]], -1) * 0.5 if moves else 0) + noise
    return TensorDict({"observation": obs, "object_state": obj, "action": action, "loc": loc, "scale": scale,
                       "action_log_prob": dist.log_prob(action),
                       "next": {"object_state": nxt, "observation": obs}}, [n])


SPEC = Composite(observation=Unbounded((6,)), object_state=Unbounded((3,)))
ACTION = Bounded(-1.0, 1.0, (2,))


@pytest.mark.parametrize("cls", [ICMReward, DisagreementReward])
def test_forward_model_rewards_fall_on_repeated_transitions(cls):
    """After 200 steps on the same transitions the novelty reward is a small fraction of
    its start. Measured after/before over seeds 0-9 (network init and data), 1 and 2
    threads alike: ICM 0.008-0.026, Disagreement 0.002-0.005; untrained, 1.0."""
    torch.manual_seed(0)
    reward = cls(observation_spec=SPEC, action_spec=ACTION, lr=3e-3)
    td = synthetic()
    before = reward(td.clone())["next", "intrinsic", reward.name].mean()
    train_a_little(reward, td, steps=200)
    after = reward(td.clone())["next", "intrinsic", reward.name].mean()
    assert after < 0.1 * before, float(after / before)


def test_rnd_reward_falls_on_repeated_observations():
    """Measured after/before over seeds 0-9, 1 and 2 threads alike: 0.013-0.017."""
    torch.manual_seed(0)
    reward = RNDReward(observation_spec=SPEC, action_spec=ACTION, lr=1e-3)
    td = synthetic()
    train_a_little(reward, td, steps=1)
    before = reward(td.clone())["next", "intrinsic", "rnd"].mean()
    train_a_little(reward, td, steps=200)
    after = reward(td.clone())["next", "intrinsic", "rnd"].mean()
    assert after < 0.1 * before, float(after / before)


#: the least gap between the estimates with and without interaction each bound must show
#: after 300 steps (measured spreads in the test's docstring)
EMPOWERMENT_GAP = {"vlb": 1.0, "kld": 0.3, "jsd": 1.0}


@pytest.mark.slow
@pytest.mark.parametrize("bound", ["vlb", "kld", "jsd"])
def test_empowerment_is_zero_without_interaction_and_positive_with_it(make_cfg, bound):
    """The same reward trained on transitions whose object does not move (true MI 0) and on
    ones whose object moves with the action (MI about 2.5 nats) tells them apart.

    Measured (issue 10) over seeds 0-7 (network init, training and held-out data; seed 0 is
    this test), one thread, estimate without / with interaction after 300 steps:
    VLB -0.13..-0.09 / 2.46..2.62; KLD -0.028..0.005 / 0.67..1.62 (the NWJ critic is still
    climbing: 0.11-0.59 at 100 steps); JSD -0.008..0.012 / 1.89..2.62. VLB on two threads
    gave the same values bit for bit (seeds 0, 1). Seed 0's KLD, 0.79, failed the old
    absolute threshold of 1.0 on every machine; the gap thresholds (``EMPOWERMENT_GAP``)
    sit well below each bound's least measured gap (VLB 2.55, KLD 0.69, JSD 1.89), and a
    reward whose bound never sees the object's next state scores a gap of 0. The spreads were
    measured with PyTorch's default init of the critics, so the test keeps it
    (``bound.zero_init=false``; zero_init became the config default later, and passes too)."""
    from empower_rl.rewards.empowerment import EmpowermentReward
    from hydra.utils import instantiate

    overrides = [f"bound={bound}"] + (["bound.zero_init=false"] if bound != "vlb" else [])
    bound_factory = instantiate(make_cfg(*overrides).bound)
    estimates = {}
    for moves in (False, True):
        torch.manual_seed(0)
        reward = EmpowermentReward(observation_spec=SPEC, action_spec=ACTION, bound=bound_factory,
                                   negatives=4, lr=1e-3)
        # fresh transitions every step, as each collected batch is in training
        for step in range(300):
            reward.update(synthetic(256, moves, seed=10 + step))
        held_out = synthetic(1024, moves, seed=1)
        estimates[moves] = float(reward(held_out)["next", "intrinsic", "empowerment"].mean())
    assert abs(estimates[False]) < 0.25, estimates
    assert estimates[True] - estimates[False] > EMPOWERMENT_GAP[bound], estimates


def test_non_finite_reward_stops_naming_reward_and_frame():
    pipeline = make_reward(observation_spec=SPEC, action_spec=ACTION,
                           components={"icm": functools.partial(ICMReward)})
    td = synthetic(8)
    td["next", "object_state"][0, 0] = float("nan")
    td.set(("next", "reward"), torch.zeros(8, 1))
    with pytest.raises(RewardError, match=r"reward icm: 1 non-finite values at frame 1234"):
        pipeline.apply(td, frames=1234)


def test_non_finite_loss_stops_before_the_optimizer_step():
    reward = ICMReward(observation_spec=SPEC, action_spec=ACTION)
    before = [p.clone() for p in reward.parameters()]
    td = synthetic(8)
    td["object_state"][0, 0] = float("inf")
    with pytest.raises(RewardError, match="reward icm: loss is"):
        reward.update(td, frames=50)
    assert all(torch.equal(a, b) for a, b in zip(before, reward.parameters()))


def test_reward_without_object_state_names_the_key_and_task(make_cfg, tmp_path, monkeypatch):
    from empower_rl.config import ConfigError
    from empower_rl.train import run

    from .conftest import TINY

    cfg = make_cfg(*TINY, "reward=icm")
    cfg.env.task = "FetchReach-v4"  # a gymnasium-robotics task with no object
    cfg.env.backend = "gymnasium"  # (the batched backend steps the suite only)
    cfg.env.kwargs = {}  # the suite's own keywords (object_rotation) are not FetchReach's
    with pytest.raises(ConfigError, match=r"task FetchReach-v4.*reward icm reads 'object_state'"):
        run(cfg, run_dir=tmp_path)
    assert not (tmp_path / "checkpoints").exists()
