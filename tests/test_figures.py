"""The paper's figures as sweeps (conf/experiment/fig*.yaml, discovered): each composes into
the jobs the paper ran, refuses a budget below one batch before writing anything, and runs
end to end at a tiny budget."""

from __future__ import annotations

import subprocess
import sys

import pytest
from omegaconf import OmegaConf

from empower_rl.app import refuse_bad_input
from empower_rl.config import ConfigError, check_group_choices, preflight, sweep_jobs, validate
from empower_rl.train import run

from .conftest import CONF, ROOT, TINY, refused

FIGURES = sorted(p.stem for p in (CONF / "experiment").glob("fig*.yaml"))
#: the skills figures (5 and 6) are one qualitative run each in the paper: seeds are ours
SKILLS = ("fig5_empowerment_diayn", "fig6_diayn")


def test_every_figure_of_the_paper_has_a_file():
    assert {"fig3a_box", "fig3b_cylinder", "fig3c_sphere", "fig3d_pr2", "fig3e_pick_place",
            "fig4_offpolicy"} <= set(FIGURES)


def swept(job, key: str) -> list[str]:
    """The values a sweep param of ``job`` takes, as Hydra's parser expands them (range(10) ...)."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    override = OverridesParser.create().parse_override(f"{key}={job.hydra.sweeper.params[key]}")
    return list(override.sweep_string_iterator()) if override.is_sweep_override() else [override.value()]


@pytest.mark.parametrize("figure", FIGURES)
def test_figure_sweeps_the_papers_methods_and_seeds_once_each(figure):
    jobs = sweep_jobs([f"experiment={figure}", "seed=0"])  # one job per method (all seeds: 5 s a figure)
    params = OmegaConf.to_container(jobs[0].hydra.sweeper.params)
    check_group_choices([f"{k}={v}" for k, v in params.items()])  # every swept option has a file
    for job in jobs:
        validate(job)
    pr2 = jobs[0].env.name.startswith("pr2")
    seeds = 3 if figure in SKILLS else 8 if pr2 else 10  # the paper's seeds (skills: ours)
    assert swept(jobs[0], "seed") == [str(s) for s in range(seeds)]
    assert {job.collector.num_envs for job in jobs} == {40 if pr2 else 60}  # and env counts
    assert len({job.logger.group for job in jobs}) == 1 and jobs[0].logger.group
    assert OmegaConf.to_container(jobs[0].hydra.sweep, resolve=False)["dir"].startswith(
        f"multirun/{jobs[0].logger.group}/")
    assert "bound" not in params  # no figure here is about bounds: no jobs that differ only in one
    configs = {OmegaConf.to_yaml(OmegaConf.masked_copy(job, [k for k in job if k != "hydra"])) for job in jobs}
    assert len(configs) == len(jobs) == len(swept(jobs[0], next(k for k in params if k != "seed")))


@pytest.mark.parametrize("figure", FIGURES)
def test_one_override_sets_every_jobs_budget(figure):
    jobs = sweep_jobs([f"experiment={figure}", "collector.total_frames=2000000", "seed=0"])
    assert {job.collector.total_frames for job in jobs} == {2_000_000}


def test_figure_3e_pairs_her_with_empowerment_and_its_alias_runs_her_alone():
    jobs = sweep_jobs(["experiment=fig3e_pick_place", "seed=0"])
    assert [(j.hydra.runtime.choices.algorithm, j.hydra.runtime.choices.reward) for j in jobs] == [
        ("ppo", "empowerment_icm"), ("ddpg_her", "none")]
    her = sweep_jobs(["experiment=figure3e_her"])
    assert {(j.hydra.runtime.choices.algorithm, j.logger.group) for j in her} == {("ddpg_her", "fig3e_pick_place")}
    assert OmegaConf.to_container(her[0].algorithm) == OmegaConf.to_container(jobs[1].algorithm)


def test_the_two_skills_figures_differ_only_in_the_reward():
    fig5, fig6 = (sweep_jobs([f"experiment={f}", "seed=0"])[0] for f in SKILLS)
    assert (fig5.hydra.runtime.choices.reward, fig6.hydra.runtime.choices.reward) == ("empowerment_diayn", "diayn")
    assert fig5.reward.components.diayn == fig6.reward.components.diayn  # the same skills, same discriminator
    assert "empowerment" in fig5.reward.components and "empowerment" not in fig6.reward.components
    # Empowerment+DIAYN is the paper's Empowerment+ICM, adaptive switch included, plus DIAYN
    emp_icm = sweep_jobs(["experiment=fig3a_box", "reward=empowerment_icm", "seed=0"])[0].reward
    assert fig5.reward.adaptive == emp_icm.adaptive and fig5.reward.adaptive.icm == "icm"
    assert {k: v for k, v in fig5.reward.components.items() if k != "diayn"} == dict(emp_icm.components)
    assert fig6.reward.adaptive is None and list(fig6.reward.components) == ["diayn"]
    rest = [k for k in fig5 if k not in ("hydra", "reward", "logger")]
    assert OmegaConf.masked_copy(fig5, rest) == OmegaConf.masked_copy(fig6, rest)


def train(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "train.py"), *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)


@pytest.mark.parametrize("mode", ["-m", "run"])
def test_a_budget_below_one_batch_is_refused_before_anything_is_written(tmp_path, mode, capsys):
    out = tmp_path / "out"
    where = f"hydra.sweep.dir={out}" if mode == "-m" else f"hydra.run.dir={out}"
    sweep = ["-m", "seed=0,1,2"] if mode == "-m" else []
    line = refused(refuse_bad_input, [*sweep, "experiment=fig3a_box", "collector.total_frames=2000", where],
                   capsys)
    assert line == "error: collector.total_frames=2000: must be at least collector.frames_per_batch=3000"
    assert not out.exists()


def test_a_sweep_override_that_one_of_its_algorithms_lacks_is_refused_before_the_sweep_starts(tmp_path):
    """fig4 with PPO's epochs: its sac jobs cannot take it; refused before the ppo jobs run."""
    with pytest.raises(ConfigError, match=r"^algorithm\.epochs: no such setting; algorithm accepts hidden, lr, gamma, "
                                          r"tau, .* \(sweep job \d+: algorithm=sac "):
        preflight(["-m", "experiment=fig4_offpolicy", "algorithm.epochs=3", f"hydra.sweep.dir={tmp_path / 'sweep'}"])
    assert not (tmp_path / "sweep").exists()


def test_a_sweep_into_a_directory_that_holds_its_runs_is_refused_with_resume_null(tmp_path):
    """resume=null (always fresh) refuses to sweep over runs; resume=auto, the default, lets
    the re-run continue them (tests/test_survival.py runs that)."""
    from empower_rl import checkpoint

    checkpoint.save(tmp_path / "1", {"frames": 7})
    before = sorted(p.name for p in tmp_path.rglob("*"))
    with pytest.raises(ConfigError, match=rf"^hydra.sweep.dir={tmp_path}: job 1 already holds a run"):
        preflight(["-m", "experiment=fig3a_box", "seed=0,1", "resume=null", f"hydra.sweep.dir={tmp_path}"])
    assert sorted(p.name for p in tmp_path.rglob("*")) == before
    preflight(["-m", "experiment=fig3a_box", "seed=0,1", "resume=null", f"hydra.sweep.dir={tmp_path / 'fresh'}"])
    preflight(["-m", "experiment=fig3a_box", "seed=0,1", f"hydra.sweep.dir={tmp_path}"])


@pytest.mark.slow
@pytest.mark.parametrize("figure", FIGURES)
def test_each_algorithm_of_a_figure_trains_at_a_tiny_budget(figure, tmp_path):
    jobs = sweep_jobs([f"experiment={figure}", "seed=0", *TINY])
    first = {}
    for job in jobs:
        first.setdefault(job.hydra.runtime.choices.algorithm, job)
    for algorithm, job in first.items():
        cfg = OmegaConf.masked_copy(job, [k for k in job if k != "hydra"])  # run() outside Hydra
        run(cfg, run_dir=tmp_path / algorithm)
        assert (tmp_path / algorithm / "csv" / "scalars" / "reward" / "extrinsic.csv").read_text().split()[-1] \
            .startswith("200,")


@pytest.mark.slow
@pytest.mark.cli
def test_a_figure_sweep_from_the_command_line_plots(tmp_path):
    sweep = tmp_path / "fig3a_box"
    result = train("-m", "experiment=fig3a_box", "reward=none,icm", "seed=0", *TINY,
                   f"hydra.sweep.dir={sweep}")
    assert result.returncode == 0, result.stderr[-2000:]
    plotted = subprocess.run([sys.executable, "-m", "empower_rl.analysis.plot", str(sweep), "--metric",
                              "train/episode_return", "--out", str(tmp_path / "f.png"), "--table",
                              str(tmp_path / "f.md")], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert plotted.returncode == 0, plotted.stderr
    assert plotted.stdout.startswith("fig3a_box: 2 runs in 2 methods by reward (none 1, icm 1)")
    table = (tmp_path / "f.md").read_text()
    assert "| none | 1 | 200 |" in table and "train/object_moved_fraction (last 10 %)" in table
