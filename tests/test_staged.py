"""The staged sweep driver: jobs from an experiment's sweep, stage by stage, resumable."""

from __future__ import annotations

import pytest

from empower_rl import checkpoint
from empower_rl.analysis import staged


def test_sweep_jobs_expand_the_experiments_params_and_seeds_replace_its_seed_list():
    jobs = staged.sweep_jobs("fig3a_box")
    assert len(jobs) == 4 * 10 and jobs[0] == ["reward=none", "seed=0"] and jobs[3] == ["reward=empowerment_icm", "seed=0"]
    # an alias experiment's params come through its defaults; seeds replace the seed list
    assert staged.sweep_jobs("figure3e_her", seeds=[3, 4]) == [["method=her", "seed=3"], ["method=her", "seed=4"]]
    assert staged.job_name(["reward=empowerment_icm", "algorithm=ppo", "seed=2"]) == "empowerment_icm-ppo-s2"


def test_unknown_experiment_is_one_line():
    with pytest.raises(SystemExit, match="experiment=fig9: no such experiment; choose one of"):
        staged.sweep_jobs("fig9")


def test_bad_stages_are_one_line(tmp_path):
    with pytest.raises(SystemExit, match="--stages=800,400: expected positive, increasing"):
        staged.main(["smoke", "--root", str(tmp_path), "--stages", "800,400"])


def test_bad_parallel_is_one_line(tmp_path):
    with pytest.raises(SystemExit, match="--parallel=0: expected a positive number of jobs at once"):
        staged.main(["smoke", "--root", str(tmp_path), "--stages", "400", "--parallel", "0"])
    assert not any(tmp_path.iterdir())  # nothing written


def test_status_of_a_sweep_not_started_runs_nothing(tmp_path, capsys):
    root = tmp_path / "sweep"
    assert staged.main(["fig3a_box", "--root", str(root), "--stages", "500,1000", "--seeds", "0", "--status"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in lines] == ["none-s0", "icm-s0", "disagreement-s0", "empowerment_icm-s0"]
    assert all(line.split()[1:] == ["0", "frames", "next", "stage", "500"] for line in lines)
    assert not root.exists()


def test_status_gives_each_jobs_rate_and_the_hours_left_at_its_rates(tmp_path, capsys):
    """Rates from each job's perf/batch_s (its first batch's start-up left out); a job not
    started takes the median rate; hours add up job by job and divide by --parallel."""
    root = tmp_path / "sweep"

    def batches(name: str, rows: list[tuple[int, float]]) -> None:
        csv = root / name / "csv" / "scalars" / "perf" / "batch_s.csv"
        csv.parent.mkdir(parents=True)
        csv.write_text("".join(f"{f},{s}\n" for f, s in rows))

    batches("icm-s0", [(100_000, 2000.0), (200_000, 1000.0), (300_000, 1000.0)])  # 100 frames/s
    batches("empowerment_icm-s0", [(100_000, 5.0), (200_000, 2000.0)])  # 50 frames/s
    args = ["fig3a_box", "--root", str(root), "--stages", "500000,1000000", "--seeds", "0", "--status"]
    assert staged.main([*args, "--parallel", "2"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[1].split()[1:] == ["0", "frames", "next", "stage", "500,000", "(300,000", "logged)", "100", "frames/s"]
    assert lines[3].split()[-2:] == ["50", "frames/s"] and lines[0].split()[-1] == "500,000"  # none-s0: no rate
    # stage 500k: none and disagreement 500k at the median 75 frames/s, icm 200k at 100, emp 300k at 50:
    # 6,667 + 6,667 + 2,000 + 6,000 s = 5.93 h, over 2 jobs at once 3.0 h; to 1M: 49,667 s / 2 = 6.9 h
    assert lines[4].startswith("stage 500,000: 0 of 4 jobs there, 1.50M frames to go, ~3.0 h; "
                               "all stages: 3.50M frames, ~6.9 h at 2 job(s) at once"), lines[4]
    assert "median 75 frames/s" in lines[4]
    assert staged.main(args) == 0  # one job at a time: twice the hours
    assert "~5.9 h; all stages: 3.50M frames, ~13.8 h at 1 job(s)" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.cli  # each stage of each job is a python train.py process
def test_stages_resume_each_job_in_place_and_a_rerun_skips_finished_ones(tmp_path, capsys):
    args = ["smoke", "--root", str(tmp_path), "--stages", "400,800", "--seeds", "0,1", "--parallel", "2",
            "--", "logger=csv", "progress=false", "collector.frames_per_batch=400"]
    assert staged.main(args) == 0
    out = capsys.readouterr().out
    # two jobs side by side, and every job's first stage ran before any job's second
    starts = [line.split()[1:4] for line in out.splitlines() if line.startswith("run ")]
    assert sorted(map(tuple, starts[:2])) == [("s0:", "0", "->"), ("s1:", "0", "->")] and len(starts) == 4
    for run in ("s0", "s1"):
        assert checkpoint.load(tmp_path / run)["frames"] == 800
        rows = (tmp_path / run / "csv" / "scalars" / "loss" / "policy.csv").read_text().split()
        assert [int(r.split(",")[0]) for r in rows] == [400, 800]  # the second stage continued
    assert staged.main(args) == 0
    out = capsys.readouterr().out
    assert "skip s0: 800 frames (stage 800)" in out and "skip s1: 800 frames (stage 800)" in out
    assert staged.main([*args[:7], "--status"]) == 0
    assert capsys.readouterr().out.split() == ["s0", "800", "frames", "done", "s1", "800", "frames", "done"]


def test_an_interrupted_stage_starts_no_further_job(tmp_path, monkeypatch):
    started = []

    def run_stage(experiment, job, run_dir, frames, extra):
        started.append(run_dir.name)
        if len(started) == 1:
            raise KeyboardInterrupt  # what Ctrl-C raises while the driver waits on the first job
        return 0

    monkeypatch.setattr(staged, "run_stage", run_stage)
    with pytest.raises(KeyboardInterrupt):
        staged.main(["fig3a_box", "--root", str(tmp_path), "--stages", "500,1000", "--seeds", "0"])
    assert started == ["none-s0"]  # the three queued jobs of the stage and the next stage never start


def multirun_dirs(*argv: str) -> list[str]:
    """The job directories ``python train.py -m <argv>`` writes, relative to the sweep dir."""
    from empower_rl.config import sweep_job_dir, sweep_jobs, sweep_subdir

    overrides = [*argv, *sweep_subdir(["-m", *argv])]
    return [str(sweep_job_dir(job, num).relative_to(job.hydra.sweep.dir)) for num, job in enumerate(sweep_jobs(overrides))]


def test_a_multirun_names_its_job_dirs_by_what_differs_as_the_staged_driver_does(tmp_path):
    sweep = f"hydra.sweep.dir={tmp_path / 'sweep'}"
    assert multirun_dirs("experiment=fig4_offpolicy", "debug=tiny", "seed=0", sweep) == ["ppo-s0", "sac-s0"]
    assert multirun_dirs("experiment=smoke", "seed=0,1", sweep) == ["s0", "s1"]
    assert multirun_dirs("experiment=smoke", "reward=icm,rnd", sweep) == ["icm-s0", "rnd-s0"]
    for experiment in ("fig3a_box", "fig3e_pick_place", "figure3e_her"):  # the same names as analysis.staged's
        named = multirun_dirs(f"experiment={experiment}", "seed=0,1", sweep)
        assert sorted(named) == sorted(staged.job_name(job) for job in staged.sweep_jobs(experiment, seeds=[0, 1]))
    # a subdir the command line sets is kept; a sweep started with numbered jobs goes on in them
    assert multirun_dirs("seed=0,1", "hydra.sweep.subdir=run${hydra.job.num}", sweep) == ["run0", "run1"]
    checkpoint.save(tmp_path / "sweep" / "1", {"frames": 7})
    assert multirun_dirs("experiment=smoke", "seed=0,1", sweep) == ["0", "1"]


def test_two_jobs_named_alike_are_refused_in_one_line(tmp_path):
    from empower_rl.config import ConfigError, preflight

    with pytest.raises(ConfigError, match=r"^hydra.sweep.subdir=same: jobs 0 and 1 would both write to .*/same; "):
        preflight(["-m", "seed=0,1", "hydra.sweep.subdir=same", f"hydra.sweep.dir={tmp_path / 'sweep'}"])
    assert not (tmp_path / "sweep").exists()
