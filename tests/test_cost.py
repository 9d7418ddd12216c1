"""analysis.cost: a figure's jobs from its sweep, rates from runs with known batch times, the
hours computed by hand, one real measurement, and bad input in one line."""

from __future__ import annotations

import subprocess
import sys

import pytest

from empower_rl.analysis import cost

from .conftest import ROOT
from .test_plot import make_run


def cli(*args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "empower_rl.analysis.cost", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def test_makespan_puts_the_longest_jobs_first_on_the_slot_that_frees_first():
    assert cost.makespan([2, 3, 2, 3, 2], 2) == 7  # 3 | 3, then 2 -> 5 | 3, 2 -> 5 | 5, 2 -> 7
    assert cost.makespan([2, 3, 2, 3, 2], 64) == 3
    assert cost.makespan([1.5] * 4, 1) == 6
    assert cost.makespan([], 8) == 0


def test_jobs_of_a_figure_are_its_sweep_with_the_overrides():
    jobs = cost.experiment_jobs("fig4_offpolicy", ["seed=range(2)", "collector.total_frames=90000"])
    assert [j.kind for j in jobs] == ["fetch_sphere/ppo/empowerment_icm"] * 2 + ["fetch_sphere/sac/empowerment_icm"] * 2
    assert {j.frames for j in jobs} == {90000} and {j.batch for j in jobs} == {3000}
    assert [j.warmup for j in jobs] == [0, 0, 10000, 10000]  # SAC's warmup_frames
    assert "algorithm=sac" in jobs[2].overrides and "seed=1" in jobs[3].overrides
    # the paper's budget and seeds when nothing is overridden; HER through its method
    her = cost.experiment_jobs("fig3e_pick_place")
    assert len(her) == 20 and {j.frames for j in her} == {5_000_000}
    assert {j.kind for j in her} == {"fetch_pick_place/ppo/empowerment_icm", "fetch_pick_place/ddpg_her/none"}


def test_rate_of_runs_is_their_frames_over_their_batch_seconds(tmp_path):
    # run a: 3 batches of 100 frames at 100, 50, 100 frames/s = 300 frames in 4 s;
    # run b (same kind): 2 batches at 200 frames/s = 200 frames in 1 s; pooled: 500 / 5 s
    make_run(tmp_path / "a", {"perf/frames_per_s": [(100, 100.0), (200, 50.0), (300, 100.0)]})
    make_run(tmp_path / "b", {"perf/frames_per_s": [(100, 200.0), (200, 200.0)]})
    make_run(tmp_path / "c", {"perf/frames_per_s": [(3000, 10.0), (6000, 30.0)]}, reward="none")  # 6000 / 400 s
    rates = cost.run_rates([tmp_path])
    assert rates["fetch_box/ppo/icm"].fps == pytest.approx(100.0)
    assert rates["fetch_box/ppo/icm"].source == "2 runs, 5 batches"
    assert rates["fetch_box/ppo/none"].fps == pytest.approx(15.0)
    # skip drops the early batches (a warm-up): run a from 200 on is 200 frames in 3 s
    assert cost.run_rates([tmp_path / "a"], skip=100)["fetch_box/ppo/icm"].fps == pytest.approx(200 / 3)


def test_a_gap_in_the_log_is_not_counted_as_frames(tmp_path):
    # a resume from an older checkpoint leaves 200-600 unlogged: 3 batches of 100, not 500 frames
    make_run(tmp_path / "a", {"perf/frames_per_s": [(100, 100.0), (200, 100.0), (700, 100.0)]})
    rate = cost.run_rates([tmp_path])["fetch_box/ppo/icm"]
    assert rate.fps == pytest.approx(100.0) and rate.source == "1 runs, 3 batches"


def test_a_given_rate_wins_over_runs_and_a_later_pattern_over_an_earlier_one():
    measured = {"fetch_box/ppo/icm": cost.Rate(100.0, "runs")}
    given = cost.parse_rates(["fetch_box/ppo/*=500", "*/icm=700"])
    assert cost.rate_of("fetch_box/ppo/icm", measured, given).fps == 700
    assert cost.rate_of("fetch_box/ppo/none", measured, given).fps == 500
    assert cost.rate_of("fetch_box/ppo/icm", measured, []).fps == 100
    assert cost.rate_of("pr2_box/ppo/none", measured, given) is None


def test_table_has_the_hand_computed_hours(tmp_path):
    # 2 seeds x (PPO at 1,000 frames/s, SAC at 100) x 360,000 frames: PPO jobs 0.1 h, SAC 1 h;
    # 2.2 job-hours, 4.4 core-hours at 2 cores, 1 h on 64 slots, SAC 1 attempt of 240 min
    done = cli("--experiments", "fig4_offpolicy", "--rate", "*/ppo/*=1000", "--rate", "*/sac/*=100",
               "--out", str(tmp_path / "cost.md"), "--", "seed=range(2)", "collector.total_frames=360000")
    assert done.returncode == 0, done.stderr
    text = (tmp_path / "cost.md").read_text()
    assert "| fig4_offpolicy | 4 | 360,000 | 1,440,000 | 2.2 | 4.4 | 2.2 | 1.0 | 1 |" in text
    assert "| fetch_sphere/sac/empowerment_icm | 100 | --rate */sac/* |" in text
    # two figures: a total row; a kind with no rate is a ? and is named on stderr
    done = cli("--experiments", "fig4_offpolicy,fig3d_pr2", "--rate", "*/ppo/*=1000", "--parallel", "1",
               "--", "seed=range(2)", "collector.total_frames=360000")
    assert done.returncode == 0, done.stderr
    assert "| fig3d_pr2 | 6 | 360,000 | 2,160,000 | 36 min | 1.2 | 36 min | 36 min | 1 |" in done.stdout
    assert "| fig4_offpolicy | 4 | 360,000 | 1,440,000 | ? |" in done.stdout
    assert "| **all** | 10 |  | 3,600,000 | ? |" in done.stdout
    assert "no rate for fetch_sphere/sac/empowerment_icm: pass --rate" in done.stderr


@pytest.mark.slow
def test_measure_trains_one_job_of_a_kind_and_prices_it_at_its_rate():
    done = cli("--experiments", "fig3d_pr2", "--measure", "80", "--", "reward=icm", "seed=0",
               "collector.total_frames=1000000", "collector.num_envs=4", "collector.num_workers=1",
               "collector.frames_per_batch=40")
    assert done.returncode == 0, done.stderr
    assert "measuring pr2_box/ppo/icm: 120 frames (40 not counted)" in done.stderr
    row = next(line for line in done.stdout.splitlines() if line.startswith("| pr2_box/ppo/icm |"))
    fps = float(row.split("|")[2].replace(",", ""))
    assert fps > 0 and "measured here, 80 frames" in row
    hours = 1_000_000 / fps / 3600
    assert f"| fig3d_pr2 | 1 | 1,000,000 | 1,000,000 | {cost.hours_text(hours)} |" in done.stdout


@pytest.mark.parametrize("args, message", [
    (["--rate", "fetch_box/ppo/icm"], "--rate fetch_box/ppo/icm: expected KIND_PATTERN=FRAMES_PER_S"),
    (["--rate", "*=-3"], "--rate *=-3: expected KIND_PATTERN=FRAMES_PER_S"),
    (["--experiments", "fig9"], "experiment=fig9"),
    (["--runs", "/nonexistent/runs"], "--runs /nonexistent/runs: no such directory"),
    (["--measure", "0"], "--measure 0: expected a positive number of frames"),
    (["--parallel", "0"], "expected positive integers"),
    (["--", "collector.total_frames=100"], "collector.total_frames=100: must be at least collector.frames_per_batch=3000"),
    (["--", "rewardd=icm"], "rewardd: no such setting"),
])
def test_bad_input_gets_one_line(tmp_path, args, message):
    done = cli("--experiments", "fig4_offpolicy", "--out", str(tmp_path / "cost.md"), *args)
    assert done.returncode == 2
    assert message in done.stderr and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not (tmp_path / "cost.md").exists()


def test_runs_dir_with_no_runs_is_one_line(tmp_path):
    done = cli("--runs", str(tmp_path))
    assert done.returncode == 2 and f"--runs {tmp_path}: no runs in it" in done.stderr
