"""Bad input, names and values, gets one line naming the key, and nothing is written.

One table (docs/bad_input.md lists the same refusals): every row runs through the command
line's refusal in this process (``app.refuse_bad_input``: ``config.preflight``, then exit
status 2 and one line on stderr, no run directory); tests/test_cli.py starts ``python
train.py`` on one of them. A second test holds the other side: every shipped config passes,
and every numeric setting in ``conf/`` has a value rule.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from empower_rl import checkpoint
from empower_rl.app import refuse_bad_input
from empower_rl.config import ConfigError, group_options, preflight, setting_rule, settings, validate

from .conftest import CONF, ROOT, refused

NO_CUDA = pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
SAC, HER = "algorithm=sac", ("algorithm=ddpg_her", "env=fetch_pick_place", "reward=none")

# (overrides, text the one line must contain); {saved} is a run
# directory whose checkpoint was trained with the defaults (ppo, empowerment_icm, fetch_box)
TABLE = [
    # an unknown option of each group
    (["env=fetch_bx"], "env=fetch_bx: no such env; choose one of"),
    (["algorithm=dqn"], "algorithm=dqn: no such algorithm; choose one of"),
    (["reward=curiosity"], "reward=curiosity: no such reward; choose one of"),
    (["bound=mine"], "bound=mine: no such bound; choose one of"),
    (["logger=mlflow"], "logger=mlflow: no such logger; choose one of"),
    (["collector=fast"], "collector=fast: no such collector; choose one of"),
    (["experiment=figure9"], "experiment=figure9: no such experiment; choose one of"),
    (["reward.adaptive.average=env"], "reward.adaptive.average=env: choose one of step, batch"),
    (["env.backend=foo"], "env.backend=foo: choose one of gymnasium, batched"),
    (["env.backend=gymnasium", "env.task=Nope-v0"], "env.task=Nope-v0: Environment `Nope` doesn't exist"),
    (["env.backend=gymnasium", "env.task=nomod:X-v0"], "env.task=nomod:X-v0: No module named 'nomod'"),
    (["env=fetch_pick_place", "env.task=FetchPickAndPlace-v4", "env.backend=batched"],
     "env.backend=batched: fetch_pick_place (FetchPickAndPlace-v4) is not supported by the batched backend; use env.backend=gymnasium"),
    (["env.threads=0"], "env.threads=0: must be a positive integer"),
    (["reward=diayn", "reward.components.diayn.skills=1"],
     "reward.components.diayn.skills=1: must be a number of skills >= 2"),
    (["reward=disagreement", "reward.components.disagreement.members=1"],
     "reward.components.disagreement.members=1: must be a number of members >= 2"),
    # unknown settings
    (["algorithm.lrr=1e-3"], "algorithm.lrr: no such setting; algorithm accepts hidden, lr,"),
    (["+algorithm.lrr=1e-3"], "algorithm.lrr: not a setting of algorithm=ppo, which accepts"),
    (["reward=icm", "+reward.components.icm.hiden=[64]"], "reward.components.icm.hiden: not a setting of ICMReward"),
    (["+sed=3"], "sed: not a setting; the top-level settings are"),
    (["+env.goal_conditioned=true"], "env.goal_conditioned: not a setting of an env; an env takes name, task,"),
    (["logger.backends=[mlflow]"], "logger.backends: no backend mlflow; choose from wandb, tensorboard"),
    (["algorithm.scale=gaussian"], "algorithm.scale=gaussian: choose one of state, param"),
    (["bound.activation=sigmoid"], "bound.activation=sigmoid: choose one of relu, elu, tanh, silu"),
    ([SAC, "algorithm.reward_train=replay"], "algorithm.reward_train=replay: choose one of sample, batch"),
    ([*HER, "algorithm.reward_train=epoch"], "algorithm.reward_train=epoch: choose one of sample, batch"),
    (["collector.exact_resume=true", "env.backend=gymnasium"],
     "collector.exact_resume=true: needs env.backend=batched (env.backend=gymnasium)"),
    (["collector.exact_resume=true", "collector.stagger=true"], "collector.exact_resume=true: needs collector.stagger=false"),
    (["collector.exact_resume=true", "collector.frames_per_batch=1800"],
     "collector.exact_resume=true: needs whole episodes per batch; collector.frames_per_batch=1800 is 30 steps per env, episodes are 50"),
    (["collector.exact_resume=yes"], "collector.exact_resume=yes: must be true or false"),
    (["collector.exact_resume=true", "collector.num_workers=1"],
     "collector.exact_resume=true: needs collector.num_workers >= 2 (got 1)"),
    (["collector.exact_resume=true", "preset=cal_batch_replay"],
     "collector.exact_resume=true: reward.components.empowerment.replay_frames > 0"),
    (["collector.exact_resume=true", SAC, "checkpoint_replay=false"],
     "collector.exact_resume=true: needs checkpoint_replay=true"),
    ([SAC, "algorithm.draw_ahead=true"], "algorithm.draw_ahead=true: needs algorithm.reward_train=batch (got sample)"),
    ([SAC, "algorithm.draw_ahead=1"], "algorithm.draw_ahead=1: must be true or false"),
    ([SAC, "algorithm.reward_train=batch", "algorithm.draw_chunk=0"], "algorithm.draw_chunk=0: must be a positive integer"),
    ([SAC, "algorithm.loss_impl=fast"], "algorithm.loss_impl=fast: choose one of torchrl, lean"),
    (["update_threads=0"], "update_threads=0: must be a positive integer or null"),
    (["seed=[1"], "seed=[1: not an override Hydra parses"),
    # budgets and rates
    (["collector.total_frames=0"], "collector.total_frames=0: must be a positive integer"),
    (["collector.num_envs=0"], "collector.num_envs=0: must be a positive integer"),
    (["algorithm.lr=-1e-4"], "algorithm.lr=-0.0001: must be a number > 0"),
    (["algorithm.lr=abc"], "algorithm.lr=abc: must be a number > 0"),
    ([SAC, "algorithm.lr=0"], "algorithm.lr=0: must be a number > 0"),
    ([*HER, "algorithm.lr=-1"], "algorithm.lr=-1: must be a number > 0"),
    (["reward=icm", "reward.components.icm.lr=0"], "reward.components.icm.lr=0: must be a number > 0"),
    ([SAC, "algorithm.batch_size=0"], "algorithm.batch_size=0: must be a positive integer"),
    ([*HER, "algorithm.batch_size=-256"], "algorithm.batch_size=-256: must be a positive integer"),
    (["algorithm.epochs=0"], "algorithm.epochs=0: must be a positive integer"),
    (["algorithm.minibatch_size=-5"], "algorithm.minibatch_size=-5: must be a positive integer"),
    (["algorithm.hidden=[64,0]"], "algorithm.hidden=[64, 0]: must be a list of positive integers"),
    (["checkpoint_every_frames=0"], "checkpoint_every_frames=0: must be a positive integer or null"),
    (["evaluation.episodes=0"], "evaluation.episodes=0: must be a positive integer"),
    (["seed=-1"], "seed=-1: must be an integer >= 0"),
    # ranges
    (["algorithm.gamma=1.5"], "algorithm.gamma=1.5: must be a number in (0, 1]"),
    (["algorithm.gamma=0"], "algorithm.gamma=0: must be a number in (0, 1]"),
    ([*HER, "algorithm.gamma=1.01"], "algorithm.gamma=1.01: must be a number in (0, 1]"),
    (["algorithm.lmbda=1.2"], "algorithm.lmbda=1.2: must be a number in [0, 1]"),
    (["algorithm.clip_epsilon=0"], "algorithm.clip_epsilon=0: must be a number in (0, 1)"),
    ([SAC, "algorithm.tau=2"], "algorithm.tau=2: must be a number in (0, 1]"),
    (["reward.beta=-0.01"], "reward.beta=-0.01: must be a number >= 0"),
    # the rest of the rules on the constructors' parameters (empower_rl.constraints), one row each
    ([*HER, "algorithm.polyak=1.5"], "algorithm.polyak=1.5: must be a number in [0, 1]"),
    ([*HER, "algorithm.random_eps=-0.1"], "algorithm.random_eps=-0.1: must be a number in [0, 1]"),
    ([*HER, "algorithm.replay_k=-1"], "algorithm.replay_k=-1: must be an integer >= 0"),
    ([*HER, "algorithm.noise_eps=-1"], "algorithm.noise_eps=-1: must be a number >= 0"),
    ([*HER, "algorithm.clip_obs=0"], "algorithm.clip_obs=0: must be a number > 0"),
    ([*HER, "algorithm.clip_return=0"], "algorithm.clip_return=0: must be a number > 0 or null"),
    ([*HER, "algorithm.target_update_every=0"], "algorithm.target_update_every=0: must be a positive integer"),
    ([SAC, "algorithm.buffer_size=0"], "algorithm.buffer_size=0: must be a positive integer"),
    ([SAC, "algorithm.warmup_frames=-1"], "algorithm.warmup_frames=-1: must be an integer >= 0"),
    ([SAC, "algorithm.updates_per_frame=0"], "algorithm.updates_per_frame=0: must be a number > 0"),
    ([SAC, "algorithm.target_entropy=high"], "algorithm.target_entropy=high: must be auto or a finite number"),
    (["algorithm.entropy_coeff=-1"], "algorithm.entropy_coeff=-1: must be a number >= 0"),
    (["algorithm.max_grad_norm=0"], "algorithm.max_grad_norm=0: must be a number > 0"),
    (["algorithm.policy_head_gain=-1"], "algorithm.policy_head_gain=-1: must be a number >= 0 or null"),
    (["algorithm.obs_norm=1"], "algorithm.obs_norm=1: must be true or false"),
    (["evaluation.sampled=yes"], "evaluation.sampled=yes: must be true or false"),
    (["bound.glu_layers=-1"], "bound.glu_layers=-1: must be an integer >= 0"),
    (["bound.glu_gates=0"], "bound.glu_gates=0: must be a positive integer"),
    (["bound=vlb", "bound.log_std_bounds=[2,-5]"], "bound.log_std_bounds=[2, -5]: must be a pair [low, high] with low < high"),
    (["reward=empowerment_diayn", "reward.weights.diayn=-1"], "reward.weights.diayn=-1: must be a number >= 0"),
    (["reward.norm_window=1"], "reward.norm_window=1: must be a number of values >= 2 or null"),
    (["reward.adaptive.threshold=inf"], "reward.adaptive.threshold=inf: must be a finite number"),
    (["reward.adaptive.slope=0"], "reward.adaptive.slope=0: must be a number > 0"),
    (["reward.adaptive.calibrate=1"], "reward.adaptive.calibrate=1: must be a number of batches >= 2 or null"),
    (["reward.components.empowerment.negatives=0"], "reward.components.empowerment.negatives=0: must be a positive integer"),
    (["reward.components.empowerment.minibatch_size=0"],
     "reward.components.empowerment.minibatch_size=0: must be a positive integer or null"),
    (["reward=rnd", "reward.components.rnd.features=0"], "reward.components.rnd.features=0: must be a positive integer"),
    # the collector's arithmetic
    (["collector.frames_per_batch=3001"], "collector.frames_per_batch=3001: must be a multiple of collector.num_envs=60"),
    (["collector.num_envs=5"], "collector.num_envs=5: must be divisible by collector.num_workers=2"),
    (["collector.total_frames=100"], "collector.total_frames=100: must be at least collector.frames_per_batch=3000"),
    # a sweep: every job is checked before Hydra writes the sweep directory
    (["-m", "seed=0,1", "algorithm.gamma=2"], "algorithm.gamma=2: must be a number in (0, 1]"),
    # the machine
    pytest.param(["device=cuda"], "device=cuda: CUDA is not available on this machine", marks=NO_CUDA),
    (["device=gpu"], "device=gpu: not a torch device; choose cpu, cuda or cuda:<index>"),
    # resume
    (["resume=/no/such/run"], "resume=/no/such/run: no such checkpoint"),
    (["resume={saved}", "env=fetch_sphere"], "env.task EmpowerRL/FetchBox-v0 (now EmpowerRL/FetchSphere-v0)"),
    (["resume={saved}", "reward=icm"], "another reward icm, empowerment (now icm)"),
    (["resume={saved}", SAC], "another algorithm empower_rl.algorithms.ppo.PPO (now empower_rl.algorithms.sac.SAC)"),
    (["resume={saved}", "bound=vlb"], "another bound empower_rl.bounds.JSDBound (now empower_rl.bounds.VLBBound)"),
    (["resume={corrupt}"], "no intact checkpoint (last.pt: "),  # both checkpoints truncated
    # logging
    (["logger.mode=foo"], "logger.mode=foo: choose one of offline, online, disabled"),
]


@pytest.fixture(scope="module")
def saved(tmp_path_factory) -> Path:
    """A run directory whose checkpoint holds the config of a run with the defaults."""
    run_dir = tmp_path_factory.mktemp("saved")
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("config")
    checkpoint.save(run_dir, {"frames": 0, "config": OmegaConf.to_container(cfg, resolve=True)})
    return run_dir


@pytest.fixture(scope="module")
def corrupt(tmp_path_factory) -> Path:
    """A run directory whose last.pt and previous.pt are both cut short (a kill mid-copy)."""
    run_dir = tmp_path_factory.mktemp("corrupt")
    for frames in (100, 200):
        checkpoint.save(run_dir, {"frames": frames, "w": torch.ones(100)})
    for name in ("last.pt", "previous.pt"):
        path = run_dir / "checkpoints" / name
        path.write_bytes(path.read_bytes()[:200])
    return run_dir


@pytest.mark.parametrize("overrides,message", TABLE, ids=lambda x: " ".join(x) if isinstance(x, list) else None)
def test_bad_config_gets_one_line_naming_the_key_and_writes_nothing(overrides, message, saved, corrupt, tmp_path, capsys):
    run_dir, sweep_dir = tmp_path / "run", tmp_path / "sweep"
    argv = [o.format(saved=saved, corrupt=corrupt) for o in overrides] + [f"hydra.run.dir={run_dir}", f"hydra.sweep.dir={sweep_dir}"]
    line = refused(refuse_bad_input, argv, capsys)  # a ConfigError: any other error propagates
    assert message in line, line
    assert not run_dir.exists() and not sweep_dir.exists()


def test_resume_auto_over_a_run_of_another_kind_is_refused(saved, tmp_path):
    """``resume=auto`` (the default) continues the run already in the directory: a run of
    another env there is named, for one run and for a re-run sweep's job, nothing written."""
    before = sorted(p.relative_to(saved) for p in saved.rglob("*"))
    with pytest.raises(ConfigError, match=r"^resume=auto: the checkpoint in .* another env.name fetch_box \(now fetch_sphere\)"):
        preflight(["env=fetch_sphere", f"hydra.run.dir={saved}"])
    preflight([f"hydra.run.dir={saved}"])  # the same kind: it continues
    sweep = tmp_path / "sweep"
    (sweep / "1").mkdir(parents=True)
    (sweep / "1" / "checkpoints").symlink_to(saved / "checkpoints")  # job 1 of an earlier sweep
    with pytest.raises(ConfigError, match=r"^resume=auto: the checkpoint in .*/sweep/1 is of a run with another reward"):
        preflight(["-m", "seed=0,1", "reward=icm", f"hydra.sweep.dir={sweep}"])
    assert sorted(p.relative_to(saved) for p in saved.rglob("*")) == before
    assert sorted(p.name for p in sweep.rglob("*")) == ["1", "checkpoints"]


def shipped_configs() -> list[list[str]]:
    """One config per option of each group, with the pairing it needs to run."""
    pairs = {"algorithm=ddpg_her": ["env=fetch_pick_place", "reward=none"]}
    groups = sorted(p.name for p in CONF.iterdir() if p.is_dir())
    return [[f"{g}={o}", *pairs.get(f"{g}={o}", [])] for g in groups for o in group_options(g)]


def test_shipped_configs_pass_and_every_numeric_setting_has_a_rule(saved):
    """The refusals refuse nothing the project ships; and a new numeric knob in conf/ gets a
    rule, on its parameter or in config.RULES (or this test names it), so its values are checked too."""
    unruled = set()
    with initialize_config_dir(str(CONF), version_base="1.3"):
        for overrides in shipped_configs():
            cfg = compose("config", overrides=overrides, return_hydra_config=True)
            validate(cfg)
            for key, value in settings(cfg):
                numeric = isinstance(value, (int, float)) or (
                    isinstance(value, list) and value and all(isinstance(v, (int, float)) for v in value))
                if numeric and setting_rule(cfg, key) is None:
                    unruled.add(key)
        validate(compose("config", overrides=[f"resume={saved}"], return_hydra_config=True))  # same kind
        validate(compose("config", overrides=["resume=auto"], return_hydra_config=True))  # not a path
    assert not unruled, ("settings without a value rule (a hint on its _target_'s parameter, "
                         f"empower_rl.constraints, or config.RULES): {sorted(unruled)}")


def test_docs_list_every_value_rule():
    """docs/bad_input.md is where a user reads what a key accepts: every pattern and every
    hint of empower_rl.constraints is in it."""
    import typing

    from empower_rl import constraints
    from empower_rl.config import RULES

    doc = (ROOT / "docs" / "bad_input.md").read_text()
    assert not [p for p, _ in RULES if f"`{p}`" not in doc]
    hints = [name for name, v in vars(constraints).items() if typing.get_origin(v) is typing.Annotated]
    assert hints and not [h for h in hints if f"`{h}`" not in doc]
