"""analysis.cost: a figure's jobs from its sweep, rates from runs with known batch times, the
hours computed by hand, one real measurement, and bad input in one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from empower_rl.analysis import cost

from .conftest import ROOT, refused
from .test_plot import make_run

LAYOUT = "60 envs x 2 workers, 100-frame batches"


def cli(*args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "empower_rl.analysis.cost", *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


def cost_tool(capsys, *args: str) -> tuple[str, str]:
    """``python -m empower_rl.analysis.cost ARGS`` in this process: its stdout and stderr."""
    capsys.readouterr()
    cost.main(list(args))
    return capsys.readouterr()


def rate_run(path: Path, rows: list[tuple[int, float]], *, reward: str = "icm", batch: int = 100,
             warmup: int | None = None, envs: int = 60) -> Path:
    """A run directory with logged batch rates and the collector (and warm-up) it ran with."""
    make_run(path, {"perf/frames_per_s": rows}, reward=reward)
    config = OmegaConf.load(path / ".hydra" / "config.yaml")
    config.collector = {"num_envs": envs, "num_workers": 2, "frames_per_batch": batch}
    config.algorithm = {} if warmup is None else {"warmup_frames": warmup}
    OmegaConf.save(config, path / ".hydra" / "config.yaml")
    return path


def test_makespan_starts_jobs_in_launch_order_on_the_slot_that_frees_first():
    assert cost.makespan([2, 3, 2, 3, 2], 2) == 6  # 2 | 3, 2 -> 4 | 3, 3 -> 4 | 6, 2 -> 6 | 6
    assert cost.makespan([1, 1, 4], 2) == 5  # a Slurm array starts the long job last
    assert cost.makespan([2, 3, 2, 3, 2], 64) == 3
    assert cost.makespan([1.5] * 4, 1) == 6
    assert cost.makespan([], 8) == 0


def test_jobs_of_a_figure_are_its_sweep_with_the_overrides():
    jobs = cost.experiment_jobs("fig4_offpolicy", ["seed=range(2)", "collector.total_frames=90000"])
    assert [j.kind for j in jobs] == ["fetch_sphere/ppo/empowerment_icm_paper"] * 2 + ["fetch_sphere/sac/empowerment_icm_paper"] * 2
    assert {j.frames for j in jobs} == {90000} and {j.batch for j in jobs} == {3000}
    assert jobs[0].layout == "60 envs x 2 workers, 3,000-frame batches"
    assert [j.warmup for j in jobs] == [0, 0, 10000, 10000]  # SAC's warmup_frames
    assert "algorithm=sac" in jobs[2].overrides and "seed=1" in jobs[3].overrides
    # the paper's budget and seeds when nothing is overridden; HER through its method
    her = cost.experiment_jobs("fig3e_pick_place")
    assert len(her) == 20 and {j.frames for j in her} == {5_000_000}
    assert {j.kind for j in her} == {"fetch_pick_place/ppo/empowerment_icm", "fetch_pick_place/ddpg_her/none"}


def test_rate_of_runs_is_their_frames_over_their_batch_seconds_past_the_first_batch(tmp_path):
    # run a: batches at 100, 50, 100 frames/s; the first is start-up: 200 frames in 2 + 1 s
    rate_run(tmp_path / "a", [(100, 999.0), (200, 50.0), (300, 100.0)])
    # run b, same kind and layout: 200 frames/s past its first batch: 200 frames in 1 s
    rate_run(tmp_path / "b", [(100, 1.0), (200, 200.0), (300, 200.0)])
    # run c, an off-policy start: the batches up to its 300 warm-up frames are not counted
    rate_run(tmp_path / "c", [(100, 900.0), (200, 900.0), (300, 900.0), (400, 10.0), (500, 30.0)],
             reward="none", warmup=300)
    # run d: another collector layout is another rate; run e: a resumed run's single row past its
    # first batch weighs one batch, not the frames before it
    rate_run(tmp_path / "d", [(200, 1.0), (400, 1.0), (600, 1.0)], envs=4, batch=200)
    rate_run(tmp_path / "e", [(1_000_000, 100.0)])
    rates = cost.run_rates([tmp_path])
    icm = rates[("fetch_box/ppo/icm", LAYOUT)]
    assert icm.fps == pytest.approx(500 / 5) and icm.source == "3 runs, 5 batches"
    assert rates[("fetch_box/ppo/none", LAYOUT)].fps == pytest.approx(200 / (10 + 10 / 3))
    assert rates[("fetch_box/ppo/icm", "4 envs x 2 workers, 200-frame batches")].fps == pytest.approx(1.0)
    assert len(rates) == 3


def test_a_run_without_a_recorded_config_is_not_counted(tmp_path):
    make_run(tmp_path / "bare", {"perf/frames_per_s": [(100, 10.0), (200, 10.0)]})  # no collector in its config
    assert cost.run_rates([tmp_path]) == {}


def test_a_given_rate_wins_over_runs_and_a_later_pattern_over_an_earlier_one():
    job = cost.Job("fetch_box/ppo/icm", LAYOUT, 1000, [], 100)
    other = cost.Job("fetch_box/ppo/none", LAYOUT, 1000, [], 100)
    measured = {("fetch_box/ppo/icm", LAYOUT): cost.Rate(100.0, "runs")}
    given = cost.parse_rates(["fetch_box/ppo/*=500", "*/icm=700"])
    assert cost.rate_of(job, measured, given).fps == 700
    assert cost.rate_of(other, measured, given).fps == 500
    assert cost.rate_of(job, measured, []).fps == 100
    assert cost.rate_of(cost.Job("fetch_box/ppo/icm", "4 envs x 1 worker, 40-frame batches", 1000, [], 40),
                        measured, []) is None
    assert cost.rate_of(cost.Job("pr2_box/ppo/none", LAYOUT, 1000, [], 100), measured, given) is None


def test_table_has_the_hand_computed_hours(tmp_path, capsys):
    # 2 seeds x (PPO at 1,000 frames/s, SAC at 100) x 360,000 frames, launched PPO first: PPO jobs
    # 0.1 h, SAC 1 h; 2.2 job-hours, 4.4 core-hours at 2 cores; 64 slots: 1 h; 1 slot: 2.2 h;
    # SAC: 1 attempt of 240 min less the 2-min signal delay
    cost_tool(capsys, "--experiments", "fig4_offpolicy", "--rate", "*/ppo/*=1000", "--rate", "*/sac/*=100",
              "--out", str(tmp_path / "cost.md"), "--", "seed=range(2)", "collector.total_frames=360000")
    text = (tmp_path / "cost.md").read_text()
    assert "| fig4_offpolicy | 4 | 360,000 | 1,440,000 | 2.2 | 4.4 | 2.2 | 1.0 | 1 |" in text
    assert "Slurm attempts per job (238 min)" in text
    assert "| fetch_sphere/sac/empowerment_icm_paper | 60 envs x 2 workers, 3,000-frame batches | 100 | --rate */sac/* |" in text
    # two figures: a total row; a kind with no rate is a ? and is named on stderr
    out, err = cost_tool(capsys, "--experiments", "fig4_offpolicy,fig3d_pr2", "--rate", "*/ppo/*=1000",
                         "--parallel", "1", "--", "seed=range(2)", "collector.total_frames=360000")
    assert "| fig3d_pr2 | 6 | 360,000 | 2,160,000 | 36 min | 1.2 | 36 min | 36 min | 1 |" in out
    assert "| fig4_offpolicy | 4 | 360,000 | 1,440,000 | ? |" in out
    assert "| **all** | 10 |  | 3,600,000 | ? |" in out
    assert "no rate for fetch_sphere/sac/empowerment_icm_paper (60 envs x 2 workers, 3,000-frame batches): pass" in err
    # a long job needs several attempts: 5M frames at 100 frames/s is 13.9 h, 238 min an attempt
    out, _ = cost_tool(capsys, "--experiments", "fig4_offpolicy", "--rate", "*=100", "--", "seed=0", "algorithm=sac")
    assert "| fig4_offpolicy | 1 | 5,000,000 | 5,000,000 | 13.9 | 27.8 | 13.9 | 13.9 | 4 |" in out, out


def test_with_no_rate_of_its_own_a_sweep_is_priced_at_the_committed_rates(capsys):
    """No --rate, --runs or --measure: the rates committed in docs/results/cost_paper.md, said
    where they come from, no ? cell; that page's own table comes out again."""
    committed = cost.committed_rates()
    assert len(committed) == 19 and committed[("fetch_sphere/sac/empowerment_icm_paper",
                                               "60 envs x 2 workers, 3,000-frame batches")].fps == 83
    out, err = cost_tool(capsys, "--experiments", "fig3a_box,fig4_offpolicy")
    page = (ROOT / "docs" / "results" / "cost_paper.md").read_text()
    for figure in ("fig3a_box", "fig4_offpolicy"):
        row = next(line for line in out.splitlines() if line.startswith(f"| {figure} |"))
        assert row in page and "?" not in row, row
    assert "| fetch_sphere/sac/empowerment_icm_paper | 60 envs x 2 workers, 3,000-frame batches | 83 | " \
           "docs/results/cost_paper.md (measured on our 2 cores, 9,000 frames) |" in out
    assert err.strip() == ("rates: the ones measured for this repository on 2 cores and committed in "
                                   "docs/results/cost_paper.md (docs/results/cost.md: how); pass --rate, --runs or "
                                   "--measure for your own machine")


def hours_of(cell: str) -> float:
    cell = cell.strip()
    return float(cell.split()[0]) / 60 if cell.endswith("min") else float(cell.replace(",", ""))


@pytest.mark.slow
@pytest.mark.cli
def test_measure_trains_one_job_of_a_kind_and_prices_it_at_its_rate():
    # 60 frames asked on 40-frame batches: rounded up to 80 timed, after the first batch
    done = cli("--experiments", "fig3d_pr2", "--measure", "60", "--", "reward=icm", "seed=0",
               "collector.total_frames=1000000", "collector.num_envs=4", "collector.num_workers=1",
               "collector.frames_per_batch=40")
    assert done.returncode == 0, done.stderr
    assert "measuring pr2_box/ppo/icm: 120 frames (40 not timed)" in done.stderr
    row = next(line for line in done.stdout.splitlines() if line.startswith("| pr2_box/ppo/icm |")).split("|")
    assert row[2].strip() == "4 envs x 1 worker, 40-frame batches" and row[4].strip() == "measured here, 80 frames"
    fps = float(row[3].replace(",", ""))  # printed to the frame/s: the rate priced is within 0.5 of it
    figure = next(line for line in done.stdout.splitlines() if line.startswith("| fig3d_pr2 |")).split("|")
    hours = hours_of(figure[5])
    slack = 0.5 if hours >= 100 else 0.05  # hours_text prints whole hours from 100 h, tenths or minutes below
    assert fps > 0 and 1_000_000 / (fps + 0.5) / 3600 - slack <= hours <= 1_000_000 / (fps - 0.5) / 3600 + slack, \
        (fps, hours)  # under load the rate fell to 22 frames/s, where rounding it moves the hours by 2 %


@pytest.mark.parametrize("args, message", [
    (["--rate", "fetch_box/ppo/icm"], "--rate fetch_box/ppo/icm: expected KIND_PATTERN=FRAMES_PER_S"),
    (["--rate", "*=-3"], "--rate *=-3: expected KIND_PATTERN=FRAMES_PER_S"),
    (["--experiments", "fig9"], "--experiments fig9: no such experiment; choose from confirm_box, confirm_cylinder, confirm_sphere, fig3a_box"),
    (["--runs", "/nonexistent/runs"], "--runs /nonexistent/runs: no such directory"),
    (["--measure", "0"], "--measure 0: expected a positive number of frames"),
    (["--parallel", "0"], "--parallel 0: expected a positive integer"),
    (["--cores-per-job", "-1"], "--cores-per-job -1: expected a positive integer"),
    (["--", "collector.total_frames=100"], "collector.total_frames=100: must be at least collector.frames_per_batch=3000"),
    (["--", "rewardd=icm"], "rewardd: no such setting"),
])
def test_bad_input_gets_one_line(tmp_path, args, message, capsys):
    """In this process; tests/test_cli.py runs one in a real process."""
    line = refused(cost.main, ["--experiments", "fig4_offpolicy", "--out", str(tmp_path / "cost.md"), *args], capsys)
    assert message in line, line
    assert not (tmp_path / "cost.md").exists()


def test_runs_dir_with_no_runs_is_one_line(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    line = refused(cost.main, ["--runs", str(tmp_path / "empty"), "--out", str(tmp_path / "cost.md")], capsys)
    assert f"--runs {tmp_path / 'empty'}: no runs in it" in line
    assert not (tmp_path / "cost.md").exists()
