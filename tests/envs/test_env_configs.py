"""conf/env/*.yaml: each names a registered task and picks the paper's bound per robot."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir

import envs
from empower_rl.config import ENV_SETTINGS
from empower_rl.envs import episode_steps

CONF = Path(__file__).resolve().parents[2] / "conf"
ENV_FILES = sorted((CONF / "env").glob("*.yaml"))
#: The paper's best bound per robot ("Maximizing Empowerment using MI Lower Bounds").
PAPER_BOUND = {"fetch": "jsd", "pr2": "vlb"}
PAPER_NUM_ENVS = {"fetch": 60, "pr2": 40}
SCHEMA = set(ENV_SETTINGS)  # every env file sets every setting the code reads


@pytest.fixture
def conf_dir(tmp_path: Path) -> Path:
    """A primary config of just ``bound`` then ``env``, over this repo's conf/env."""
    (tmp_path / "env").symlink_to(CONF / "env")
    (tmp_path / "bound").mkdir()
    for bound in ("vlb", "kld", "jsd"):
        (tmp_path / "bound" / f"{bound}.yaml").write_text(f"name: {bound}\n")
    (tmp_path / "config.yaml").write_text("defaults:\n  - bound: jsd\n  - env: fetch_box\n  - _self_\n")
    return tmp_path


@pytest.mark.parametrize("path", ENV_FILES, ids=lambda p: p.stem)
def test_env_file_schema_and_paper_defaults(path: Path, conf_dir: Path):
    robot = "pr2" if path.stem.startswith("pr2") else "fetch"
    with initialize_config_dir(str(conf_dir), version_base="1.3"):
        cfg = compose("config", overrides=[f"env={path.stem}"])
        assert cfg.bound.name == PAPER_BOUND[robot]
        assert compose("config", overrides=[f"env={path.stem}", "bound=kld"]).bound.name == "kld"
    env = cfg.env
    assert SCHEMA <= set(env), SCHEMA - set(env)
    assert env.name == path.stem
    assert env.task in envs.TASKS
    assert env.num_envs == PAPER_NUM_ENVS[robot]
    assert env.max_episode_steps is None  # the task's own: one number, on its class
    assert episode_steps(env) == envs.TASKS[env.task].max_episode_steps
    assert env.success_key in env.info_keys


def test_the_lifting_tasks_have_configs():
    tasks = {yaml.safe_load(p.read_text())["task"] for p in ENV_FILES}
    assert tasks == set(envs.TASKS)


@pytest.mark.skipif(not (CONF / "config.yaml").exists() or not (CONF / "bound").exists(),
                    reason="needs the app's conf/config.yaml and conf/bound")
@pytest.mark.parametrize("path", ENV_FILES, ids=lambda p: p.stem)
def test_the_app_config_composes_every_env(path: Path):
    # The env files override /bound; Hydra only lets a config override a group listed
    # before it, so conf/config.yaml must list bound before env.
    robot = "pr2" if path.stem.startswith("pr2") else "fetch"
    with initialize_config_dir(str(CONF), version_base="1.3"):
        cfg = compose("config", overrides=[f"env={path.stem}"])
    assert PAPER_BOUND[robot] in str(cfg.bound).lower()
