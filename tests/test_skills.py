"""Per-skill evaluation (issue 15): the fixed-skill primer, the per-skill numbers and how far
apart the skills are, training's evaluation of a skill run, and the two tools that look at a
trained skill run (analysis.skills: table, JSON, picture; analysis.video --skill/--all-skills);
bad input gets one line and writes nothing."""

from __future__ import annotations

import json
import math
import re

import imageio.v3 as iio
import pytest
import torch
from hydra import compose, initialize_config_dir
from tensordict import TensorDict
from torchrl.envs.utils import check_env_specs

from empower_rl.envs import make_env
from empower_rl.evaluate import SKILL_COLUMNS, fixed_skill_config, skill_count, skill_metrics, spread
from empower_rl.rewards.diayn import SKILL, skill_primer

from .conftest import CONF, TINY, refused

K = 5


def _env(n: int, **primer):
    cfg = {"task": "EmpowerRL/FetchBox-v0", "backend": "batched", "kwargs": {}, "max_episode_steps": 10,
           "transforms": [{"_target_": "empower_rl.rewards.diayn.skill_primer", "skills": K, **primer}]}
    return make_env(cfg, num_envs=n, seed=0)


def _skills(td) -> torch.Tensor:
    return td[SKILL].float().argmax(-1)


def test_a_fixed_skill_primer_holds_env_i_at_skill_i_mod_k_through_every_reset():
    env = _env(7, fixed=list(range(K)))
    try:
        check_env_specs(env)
        r = env.rollout(25, break_when_any_done=False)  # 10-step episodes: two resets
        assert (_skills(r) == (torch.arange(7) % K)[:, None]).all()
        assert (r[SKILL].sum(-1) == 1).all()
        td = r[:, -1]["next"].clone()
        mask = torch.zeros(7, 1, dtype=torch.bool)
        mask[3] = True
        assert (_skills(env.reset(td.set("_reset", mask))) == torch.arange(7) % K).all()  # a partial reset too
    finally:
        env.close()
    for bad in (5, [], [0, -1], True):
        with pytest.raises(ValueError, match=re.escape(f"fixed={bad!r}: expected a skill or a non-empty list of skills, integers 0-4")):
            skill_primer(K, fixed=bad)


def test_a_partial_reset_draws_a_new_skill_for_the_reset_env_only():
    env = _env(6)
    try:
        td = env.reset()
        before = _skills(td)
        drawn = set()
        for _ in range(20):
            mask = torch.zeros(6, 1, dtype=torch.bool)
            mask[0] = True
            td = env.reset(td.set("_reset", mask))
            assert torch.equal(_skills(td)[1:], before[1:])
            drawn.add(int(_skills(td)[0]))
        assert len(drawn) > 1  # env 0 does draw anew (P(one value in 20 draws) = 5 * 0.2^20)
    finally:
        env.close()


def _rollout(effector: torch.Tensor, obj: torch.Tensor, skills: int, steps: int = 4) -> TensorDict:
    """A hand-made fixed-skill rollout [E, steps]: env e moves the effector by ``effector[e]``
    and the object by ``obj[e]`` linearly, env e runs skill e % ``skills``; one episode each."""
    e = effector.shape[0]
    t = torch.linspace(0, 1, steps + 1)[None, :, None]
    grip = torch.tensor([1.3, 0.75, 0.55]) + t * effector[:, None]
    pos = torch.tensor([1.3, 0.75, 0.425]) + t * obj[:, None]
    state = torch.cat([pos, torch.zeros(e, steps + 1, 9)], -1)
    done = torch.zeros(e, steps, 1, dtype=torch.bool)
    done[:, -1] = True
    height = (pos[..., 2] - 0.425)[:, 1:]
    touch = torch.zeros(e, steps, dtype=torch.bool)
    touch[:, :2] = obj.norm(dim=-1, keepdim=True) > 0
    skill = torch.nn.functional.one_hot(torch.arange(e) % skills, skills).bool()[:, None].expand(e, steps, skills)
    return TensorDict({
        SKILL: skill, "grip_pos": grip[:, :-1], "object_state": state[:, :-1],
        "next": {"grip_pos": grip[:, 1:], "object_state": state[:, 1:], "object_height": height, "done": done,
                 "contact": touch, "grasp": touch & False, "episode_reward": torch.arange(e).float()[:, None, None]
                 .expand(e, steps, 1).clone()},
    }, [e, steps])


def test_per_skill_numbers_and_spread_of_a_rollout_whose_displacements_are_known():
    # skill 0 moves the effector 10 cm along x and the object 4 cm up; skill 1 moves it 10 cm along y
    effector = torch.tensor([[0.1, 0, 0], [0, 0.1, 0], [0.1, 0, 0], [0, 0.1, 0]])
    obj = torch.tensor([[0, 0, 0.04], [0, 0, 0], [0, 0, 0.04], [0, 0, 0]])
    metrics, table = skill_metrics(_rollout(effector, obj, 2), 2)
    assert [row["skill"] for row in table] == [0, 1] and [row["episodes"] for row in table] == [2, 2]
    assert set(table[0]) == {"skill", "episodes", *SKILL_COLUMNS}
    assert table[0]["effector_dx"] == pytest.approx(0.1) and table[0]["effector_dy"] == pytest.approx(0)
    assert table[1]["effector_dy"] == pytest.approx(0.1) and table[1]["effector_moved"] == pytest.approx(0.1)
    assert table[0]["object_dz"] == pytest.approx(0.04) and table[0]["object_height_max"] == pytest.approx(0.04)
    assert table[1]["object_moved"] == pytest.approx(0) and table[1]["contact"] == 0
    assert table[0]["contact"] == pytest.approx(0.5)  # 2 of 4 steps
    assert table[0]["return"] == pytest.approx(1.0) and table[1]["return"] == pytest.approx(2.0)  # envs (0, 2), (1, 3)
    assert metrics["eval/skills/effector_spread"] == pytest.approx(0.1 * math.sqrt(2))
    assert metrics["eval/skills/object_spread"] == pytest.approx(0.04)
    assert metrics["eval/skills/effector_spread_within"] == pytest.approx(0, abs=1e-7)
    assert metrics["eval/skill1/effector_dy"] == table[1]["effector_dy"]


def test_only_each_envs_first_episode_counts():
    """Env 0 ends its first episode at step 1 (return 7) and then carries the effector 50 cm in a
    second one; env 1 runs one episode of 3 steps: their numbers are their first episodes'."""
    r = _rollout(torch.tensor([[0.1, 0, 0], [0.1, 0, 0]]), torch.zeros(2, 3), 2, steps=3)
    r["next", "done"][0] = torch.tensor([[False], [True], [False]])
    r["next", "done"][1] = torch.tensor([[False], [False], [True]])
    r["next", "grip_pos"][0, 2] += torch.tensor([0.5, 0, 0])
    r["next", "episode_reward"][0] = torch.tensor([[3.0], [7.0], [0.5]])
    r["next", "contact"][0] = torch.tensor([True, False, True])
    _, table = skill_metrics(r, 2)
    assert table[0]["effector_dx"] == pytest.approx(0.1 * 2 / 3)  # at step 1 of the linear path
    assert table[0]["return"] == pytest.approx(7.0) and table[0]["contact"] == pytest.approx(0.5)
    assert table[1]["effector_dx"] == pytest.approx(0.1)


def test_spread_is_zero_between_skills_that_do_the_same_and_counts_the_noise_within():
    g = torch.Generator().manual_seed(0)
    noise = 0.01 * torch.randn(300, 3, generator=g)
    skill = torch.arange(300) % 3
    same = torch.tensor([0.1, 0.0, 0.0]) + noise
    between, within = spread(same, skill, 3)
    assert between < 0.005 and within == pytest.approx(0.016, rel=0.15)  # E|N(0, 0.01 I3)| = 0.016
    apart = same + 0.1 * torch.nn.functional.one_hot(skill, 3).float()
    assert spread(apart, skill, 3)[0] == pytest.approx(0.1 * math.sqrt(2), rel=0.1)


def test_fixed_skill_config_pins_the_primer_and_adds_the_info_it_reads():
    cfg = {"transforms": [{"_target_": "empower_rl.rewards.diayn.skill_primer", "skills": 3}], "info_keys": ["grasp"]}
    out = fixed_skill_config(cfg, [0, 1, 2])
    assert out["transforms"][0]["fixed"] == [0, 1, 2] and "fixed" not in cfg["transforms"][0]
    assert out["info_keys"] == ["grasp", "grip_pos", "object_height", "contact"]
    assert skill_count(cfg) == 3 and skill_count({"transforms": []}) is None


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A tiny trained run of reward=diayn (logged to W&B offline, with evaluation videos) and
    one of reward=none."""
    from empower_rl.train import run

    root = tmp_path_factory.mktemp("skill_runs")
    for reward, more in (("diayn", ["logger=wandb", "evaluation.video=true"]), ("none", [])):
        with initialize_config_dir(str(CONF), version_base="1.3"):
            cfg = compose("config", overrides=[*TINY, f"reward={reward}", *more])
        run(cfg, run_dir=root / reward)
    return root


@pytest.mark.slow
def test_training_evaluates_a_skill_run_skill_by_skill(runs):
    scalars = runs / "diayn" / "csv" / "scalars" / "eval"
    for k in range(K):
        for column in SKILL_COLUMNS:
            assert (scalars / f"skill{k}" / f"{column}.csv").read_text().strip(), (k, column)
    spread_rows = (scalars / "skills" / "effector_spread.csv").read_text().split()
    assert spread_rows and float(spread_rows[-1].split(",")[1]) >= 0
    assert not (runs / "none" / "csv" / "scalars" / "eval" / "skills").exists()


@pytest.mark.slow
def test_evaluation_video_writes_a_gif_per_skill_and_logs_it_to_wandb(runs):
    gifs = sorted((runs / "diayn" / "videos").glob("*.gif"))
    assert [p.name for p in gifs] == [f"eval_200_skill{k}.gif" for k in range(K)]
    frames = iio.imread(gifs[0])
    assert frames.shape[0] == 51 and frames.std() > 5  # reset + 50 steps, not blank
    media = list((runs / "diayn" / "wandb").glob("offline-run-*/files/media/videos/eval/video/*.gif"))
    assert len(media) == K, list((runs / "diayn" / "wandb").rglob("*.gif"))
    assert not (runs / "none" / "videos").exists()  # off by default


@pytest.mark.slow
def test_the_skills_tool_writes_a_table_json_and_picture_per_skill(runs, tmp_path):
    from empower_rl.analysis import skills

    out = tmp_path / "res" / "tiny"
    skills.main([str(runs / "diayn"), "--episodes", "2", "--out", str(out)])
    table = (tmp_path / "res" / "tiny.md").read_text()
    assert [line.split("|")[1].strip() for line in table.splitlines() if line.startswith("| ") and
            line[2].isdigit()] == [str(k) for k in range(K)]
    assert "cm between skills" in table
    data = json.loads((tmp_path / "res" / "tiny.json").read_text())
    assert len(data["table"]) == K and data["episodes"] == 2 and data["frames"] == 200
    picture = iio.imread(tmp_path / "res" / "tiny.png")
    assert picture.ndim == 3 and picture.std() > 5


@pytest.mark.slow
def test_video_plays_one_skill_or_each(runs, tmp_path):
    from empower_rl.analysis import video

    common = ["--episodes", "1", "--columns", "2", "--size", "48", "--out"]
    video.main([str(runs / "diayn"), "--skill", "3", *common, str(tmp_path / "one" / "v")])
    assert sorted(p.name for p in (tmp_path / "one").iterdir()) == ["v_sheet.png", "v_skill3_ep0.gif"]
    video.main([str(runs / "diayn"), *common, str(tmp_path / "all" / "v")])  # a skill run: each skill
    assert sorted(p.name for p in (tmp_path / "all").glob("*.gif")) == [f"v_skill{k}_ep0.gif" for k in range(K)]


@pytest.mark.slow
@pytest.mark.parametrize("module,run,args,message", [
    ("empower_rl.analysis.skills", "none", [], "its reward reads no skill; skills are for reward=diayn or reward=empowerment_diayn runs"),
    ("empower_rl.analysis.skills", "diayn", ["--episodes", "0"], "--episodes=0: must be >= 1"),
    ("empower_rl.analysis.skills", "missing", [], "no such run directory"),
    ("empower_rl.analysis.video", "diayn", ["--skill", "5"], "--skill=5: {run} has 5 skills, 0-4"),
    ("empower_rl.analysis.video", "none", ["--skill", "0"], "its reward reads no skill, so --skill/--all-skills do not apply"),
])
def test_skill_tools_bad_input_gets_one_line(runs, tmp_path, module, run, args, message, capsys):
    """``python -m <module>`` in this process; tests/test_cli.py runs one in a real process."""
    import importlib

    out = tmp_path / "out" / "x"
    tool = importlib.import_module(module)
    line = refused(tool.main, [str(runs / run), *args, "--out", str(out)], capsys)
    assert message.format(run=runs / run) in line, line
    assert not out.parent.exists()
