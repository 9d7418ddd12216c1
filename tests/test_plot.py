"""analysis.plot on synthetic run directories with known per-seed curves: the numbers drawn
and tabled are the ones computed by hand, and bad input gets one line."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from empower_rl.analysis import plot
from empower_rl.analysis.runs import Run, find_runs

from .conftest import refused

FRAMES = (100, 200, 300, 400)


def make_run(path: Path, metrics: dict[str, list[float] | list[tuple[int, float]]], *, reward: str = "icm",
             seed: int = 0, group: str | None = "fig3a_box", env: str = "fetch_box", algorithm: str = "ppo",
             method: str | None = None, logger: str = "csv", experiment: str | None = None,
             config: dict | None = None) -> Path:
    """A run directory as train.py leaves it: CSV scalars and a minimal .hydra/ (choices in
    Hydra's order: the defaults list read backwards; ``config``: more of its config.yaml)."""
    for name, rows in metrics.items():
        rows = rows if isinstance(rows[0], tuple) else list(zip(FRAMES, rows))
        csv = path / "csv" / "scalars" / f"{name}.csv"
        csv.parent.mkdir(parents=True, exist_ok=True)
        csv.write_text("".join(f"{step},{value}\n" for step, value in rows))
    (path / ".hydra").mkdir(parents=True)
    OmegaConf.save({"seed": seed, "env": {"name": env}, "logger": {"group": group}, **(config or {})},
                   path / ".hydra" / "config.yaml")
    choices = {"experiment": experiment or group, "method": method, "logger": logger, "env": env, "reward": reward,
               "algorithm": algorithm, "hydra/launcher": "basic"}
    OmegaConf.save({"hydra": {"runtime": {"choices": choices},
                              "overrides": {"task": [f"reward={reward}", f"seed={seed}"]}}},
                   path / ".hydra" / "hydra.yaml")
    return path


def plot_tool(capsys, *args: str) -> str:
    """``python -m empower_rl.analysis.plot ARGS`` in this process: what it printed."""
    capsys.readouterr()
    plot.main(list(args))
    return capsys.readouterr().out


def test_mean_ci_and_min_max_of_two_seeds_by_hand():
    frames = np.array(FRAMES, dtype=float)
    c = plot.curve([(frames, np.array([0.0, 1, 2, 3])), (frames, np.array([2.0, 3, 6, 5]))])
    np.testing.assert_array_equal(c.frames, FRAMES)
    np.testing.assert_allclose(c.mean, [1, 2, 4, 4])
    np.testing.assert_array_equal(c.min, [0, 1, 2, 3])
    np.testing.assert_array_equal(c.max, [2, 3, 6, 5])
    # two seeds: a resample's mean is a (p 1/4), (a+b)/2 (1/2) or b (1/4), so the 2.5 % and
    # 97.5 % percentiles are exactly the lower and the higher seed
    np.testing.assert_array_equal(c.lo, c.min)
    np.testing.assert_array_equal(c.hi, c.max)


def test_bootstrap_ci_matches_the_exact_bootstrap_distribution():
    values = np.array([0.0, 1.0, 2.0, 10.0])
    exact = [np.mean(draw) for draw in itertools.product(values, repeat=len(values))]  # all 4^4 resamples
    lo, hi = plot.bootstrap_ci(values, resamples=20000)
    np.testing.assert_allclose([lo, hi], np.percentile(exact, [2.5, 97.5]), atol=0.15)
    assert np.isnan(plot.bootstrap_ci(values[:1])[0])  # one seed has no interval


def test_seeds_logged_at_other_frames_are_interpolated_up_to_the_shortest():
    a = (np.array([100.0, 200, 300, 400]), np.array([0.0, 10, 20, 30]))
    b = (np.array([150.0, 250, 350]), np.zeros(3))
    c = plot.curve([a, b])
    np.testing.assert_array_equal(c.frames, [150, 200, 250, 300, 350])
    np.testing.assert_allclose(c.seeds[0], [5, 10, 15, 20, 25])
    np.testing.assert_allclose(c.mean, [2.5, 5, 7.5, 10, 12.5])


def test_smoothing_is_a_trailing_mean():
    np.testing.assert_allclose(plot.smooth(np.array([0.0, 2, 4, 10]), 2), [0, 1, 3, 7])
    np.testing.assert_allclose(plot.smooth(np.array([0.0, 2, 4, 10]), 1), [0, 2, 4, 10])


@pytest.fixture
def sweep(tmp_path: Path) -> Path:
    """fig3a-like: reward none (2 seeds, never lifts) and icm (2 seeds, lift at 300 and 200;
    seed 1 stops at 300), with one diagnostic; numbered job dirs as Hydra writes them."""
    root = tmp_path / "fig3a_box"
    make_run(root / "0", {"reward/extrinsic": [0.0] * 4, "train/contact_fraction": [0.1, 0.1, 0.2, 0.2]},
             reward="none", seed=0)
    make_run(root / "1", {"reward/extrinsic": [0.0] * 4, "train/contact_fraction": [0.1, 0.1, 0.4, 0.4]},
             reward="none", seed=1)
    make_run(root / "2", {"reward/extrinsic": [0.0, 0, 1, 2], "train/contact_fraction": [0.3, 0.3, 0.5, 0.6]},
             reward="icm", seed=0)
    make_run(root / "10", {"reward/extrinsic": [(100, 0.0), (200, 4.0), (300, 2.0)],
                           "train/contact_fraction": [(100, 0.3), (200, 0.3), (300, 0.8)]}, reward="icm", seed=1)
    return root


def test_runs_are_found_in_job_order_and_grouped_by_the_choice_that_differs(sweep):
    runs = [Run.load(p) for p in find_runs(sweep.parent)]
    assert [r.path.name for r in runs] == ["0", "1", "2", "10"]
    assert find_runs(sweep / "2") == [sweep / "2"]  # a run directory is its own one run
    assert plot.method_keys(runs, None) == ["reward"]
    assert {k: len(v) for k, v in plot.group(runs, ["reward"]).items()} == {"none": 2, "icm": 2}


def test_a_sweeps_runs_come_in_launch_order_whatever_their_directories_are_named(tmp_path):
    for num, name in enumerate(("none-s0", "icm-s0", "disagreement-s0")):
        run = make_run(tmp_path / "sweep" / name, {"reward/extrinsic": [0.0] * 4}, reward=name.split("-")[0])
        hydra = OmegaConf.load(run / ".hydra" / "hydra.yaml")
        hydra.hydra.mode, hydra.hydra.job = "MULTIRUN", {"num": num}
        OmegaConf.save(hydra, run / ".hydra" / "hydra.yaml")
    make_run(tmp_path / "sweep" / "by-hand", {"reward/extrinsic": [0.0] * 4})  # not a sweep's job: after them
    assert [p.name for p in find_runs(tmp_path)] == ["none-s0", "icm-s0", "disagreement-s0", "by-hand"]


def test_a_grid_of_two_choices_is_named_by_both_and_nothing_derived_from_them(tmp_path):
    """algorithm x reward, where neither alone splits the runs: both name the methods, and the
    choice Hydra derives from the algorithm (conf/config.yaml's debug/algorithm entry) does not."""
    runs = []
    for i, (algo, reward) in enumerate([("ppo", "none"), ("ppo", "icm"), ("sac", "none"), ("sac", "icm")]):
        path = make_run(tmp_path / str(i), {"eval/success_rate": [0.0] * 4}, reward=reward, algorithm=algo, seed=i)
        hydra = OmegaConf.load(path / ".hydra" / "hydra.yaml")
        hydra.hydra.runtime.choices["debug/algorithm@_global_"] = f"None_{algo}"
        OmegaConf.save(hydra, path / ".hydra" / "hydra.yaml")
        runs.append(Run.load(path))
    assert plot.method_keys(runs, None) == ["reward", "algorithm"]
    assert list(plot.group(runs, plot.method_keys(runs, None))) == ["none, ppo", "icm, ppo", "none, sac", "icm, sac"]


def test_a_key_a_method_does_not_have_is_left_out_of_its_label_unless_labels_would_collide(tmp_path):
    """--group-by reward --group-by reward.adaptive.average: ICM has no mix, so no "icm, None"."""
    runs = []
    for i, (reward, average) in enumerate([("icm", None), ("empowerment_icm", "step"), ("empowerment_icm", "batch")]):
        path = make_run(tmp_path / str(i), {"eval/success_rate": [0.0] * 4}, reward=reward, seed=i)
        if average is not None:
            config = OmegaConf.load(path / ".hydra" / "config.yaml")
            OmegaConf.update(config, "reward.adaptive.average", average)
            OmegaConf.save(config, path / ".hydra" / "config.yaml")
        runs.append(Run.load(path))
    keys = ["reward", "reward.adaptive.average"]
    assert list(plot.group(runs, keys)) == ["icm", "empowerment_icm, step", "empowerment_icm, batch"]
    # two methods that would both read "step" keep their full labels
    both = []
    for name in ("a", "b"):
        path = make_run(tmp_path / name, {"eval/success_rate": [0.0] * 4})
        config = OmegaConf.load(path / ".hydra" / "config.yaml")
        OmegaConf.update(config, f"reward.{name}", "step")
        OmegaConf.save(config, path / ".hydra" / "config.yaml")
        both.append(Run.load(path))
    assert list(plot.group(both, ["reward.a", "reward.b"])) == ["step, None", "None, step"]


def test_one_choice_names_the_methods_when_several_split_them_alike(tmp_path):
    """Figure 3(e) with its HER half run as experiment=figure3e_her: experiment, method,
    algorithm and reward all differ together; method names them. A logger change never splits."""
    runs = [Run.load(make_run(tmp_path / str(i), {"eval/success_rate": [0.0] * 4}, reward=reward, seed=i,
                              method=method, algorithm=algo, logger=logger, experiment=experiment,
                              group="fig3e_pick_place"))
            for i, (experiment, method, algo, reward, logger) in enumerate([
                ("figure3e_her", "her", "ddpg_her", "none", "csv"),
                ("figure3e_her", "her", "ddpg_her", "none", "wandb"),
                ("fig3e_pick_place", "empowerment_icm", "ppo", "empowerment_icm", "csv")])]
    assert plot.method_keys(runs, None) == ["method"]
    assert plot.method_keys(runs, ["algorithm"]) == ["algorithm"]


def test_table_has_the_hand_computed_numbers(sweep, tmp_path):
    out, md = tmp_path / "fig.png", tmp_path / "fig.md"
    plot.main([str(sweep), "--metric", "reward/extrinsic", "--out", str(out), "--table", str(md), "--minmax"])
    assert out.stat().st_size > 0
    rows = {line.split(" | ")[0].strip("| "): line for line in md.read_text().splitlines() if line.startswith("| ")}
    header = rows["method"]
    assert "reward/extrinsic final" in header and "first lift (frames)" in header
    assert "train/contact_fraction (last 10 %)" in header and "grasp_fraction" not in header  # absent: omitted
    # none: zeros; lift reward and contact over the last 10 % of 400 frames (frame 400 only): 0, 0
    # and 0.2, 0.4
    assert rows["none"] == "| none | 2 | 400 | 0 [0, 0] | 0 [0, 0] | never (0/2 seeds) | 0 [0, 0] | 0.3 [0.2, 0.4] |"
    # icm: curves stop at 300 (seed 1's end); final 1 and 2, best 1 and 4; first lift at 300 and 200;
    # lift reward and contact over frames >= 270 (frame 300 only): 1, 2 and 0.5, 0.8
    assert rows["icm"] == ("| icm | 2 | 300 (longest 400) | 1.5 [1, 2] | 2.5 [1, 4] | 250 (2/2 seeds) "
                           "| 1.5 [1, 2] | 0.65 [0.5, 0.8] |")


def test_max_frames_cuts_every_run_at_one_budget(sweep, tmp_path):
    md = tmp_path / "fig.md"
    plot.main([str(sweep), "--metric", "reward/extrinsic", "--table", str(md), "--max-frames", "200"])
    rows = {line.split(" | ")[0].strip("| "): line for line in md.read_text().splitlines() if line.startswith("| ")}
    # icm up to frame 200: seed 0 [0, 0] (no lift yet), seed 1 [0, 4] (lift at 200);
    # lift reward and contact over frames >= 180 (frame 200 only): 0, 4 and 0.3, 0.3
    assert rows["icm"] == "| icm | 2 | 200 | 2 [0, 4] | 2 [0, 4] | 200 (1/2 seeds) | 2 [0, 4] | 0.3 [0.3, 0.3] |"


def test_per_run_table_has_each_runs_own_last_tenth_and_lifts(sweep, tmp_path):
    # a third icm run logged at 20 frames: its last 10 % (frames >= 1800) holds 0, 1.9 and 2.0
    make_run(sweep / "11", {"reward/extrinsic": [(f, 0.0 if f < 1900 else f / 1000) for f in range(100, 2001, 100)]},
             reward="icm", seed=2)
    md = tmp_path / "fig.md"
    plot.main([str(sweep), "--metric", "reward/extrinsic", "--table", str(md), "--per-run"])
    text = md.read_text()
    assert "Per run, last 10 % of its frames:" in text
    rows = [line for line in text.split("Per run")[1].splitlines() if line.startswith("| ")]
    assert rows[0] == ("| method | run | seed | frames | reward/extrinsic (last 10 %) | train/contact_fraction (last 10 %) "
                       "| batches with lift reward | first lift (frames) |")
    assert rows[1:] == [
        "| none | 0 | 0 | 400 | 0 | 0.2 | 0 | never |",
        "| none | 1 | 1 | 400 | 0 | 0.4 | 0 | never |",
        "| icm | 2 | 0 | 400 | 2 | 0.6 | 2 | 300 |",
        "| icm | 10 | 1 | 300 | 2 | 0.8 | 2 | 200 |",  # seed 1 stops at 300: its own last tenth
        "| icm | 11 | 2 | 2,000 | 1.3 | – | 2 | 1,900 |",  # (0 + 1.9 + 2.0) / 3; it logged no contact
    ]
    plot.main([str(sweep), "--metric", "reward/extrinsic", "--table", str(md), "--per-run", "--max-frames", "200"])
    rows = [line for line in md.read_text().split("Per run")[1].splitlines() if line.startswith("| icm | 10 ")]
    assert rows == ["| icm | 10 | 1 | 200 | 4 | 0.3 | 1 | 200 |"]


def test_curves_of_a_method_use_only_its_runs_that_logged_the_metric(sweep):
    make_run(sweep / "11", {"reward/extrinsic": [0.0, 0, 0, 9], "eval/success_rate": [0.0, 0.5, 0.5, 1.0]},
             reward="icm", seed=2)
    methods = plot.group([Run.load(p) for p in find_runs(sweep)], ["reward"])
    curves = plot.curves_of(methods, ["eval/success_rate"])
    assert ("none", "eval/success_rate") not in curves
    assert len(curves["icm", "eval/success_rate"].seeds) == 1
    assert "| – | – |" in plot.table(methods, curves, ["eval/success_rate"]).splitlines()[2]  # none: no curve


def test_a_plot_summary_line_names_methods_and_files(sweep, tmp_path, capsys):
    out = plot_tool(capsys, str(sweep), "--metric", "reward/extrinsic", "--out", str(tmp_path / "f.png"),
               "--table", str(tmp_path / "f.md"))
    assert out.strip() == (f"fig3a_box: 4 runs in 2 methods by reward (none 2, icm 2); "
                           f"wrote {tmp_path / 'f.png'}, {tmp_path / 'f.md'}")


def test_without_out_the_figure_goes_next_to_the_runs(sweep, tmp_path, capsys):
    plot.main([str(sweep), "--metric", "reward/extrinsic", "--metric", "train/contact_fraction"])
    figure = sweep / "reward_extrinsic+train_contact_fraction.png"
    assert figure.stat().st_size > 0 and f"wrote {figure}" in capsys.readouterr().out
    plot.main([str(sweep / "0"), str(sweep / "2"), "--metric", "reward/extrinsic"])  # runs given one by one
    assert (sweep / "reward_extrinsic.png").stat().st_size > 0  # in the directory holding them


def bad_inputs(tmp_path: Path) -> dict[str, tuple[list[str], str]]:
    (tmp_path / "empty" / "0").mkdir(parents=True)
    make_run(tmp_path / "a" / "0", {"reward/extrinsic": [0.0] * 4})
    make_run(tmp_path / "b" / "0", {"reward/extrinsic": [0.0] * 4}, group="fig3b_cylinder", env="fetch_cylinder")
    make_run(tmp_path / "c" / "0", {"reward/extrinsic": [0.0] * 4}, env="fetch_sphere")
    make_run(tmp_path / "d" / "0", {"reward/extrinsic": [(100, 0.0), (200, 0.0)]})
    make_run(tmp_path / "d" / "1", {"reward/extrinsic": [(300, 0.0), (400, 0.0)]}, seed=1)
    a, m = str(tmp_path / "a"), ["--metric", "reward/extrinsic"]
    return {
        "no such dir": ([str(tmp_path / "nope"), *m], f"error: {tmp_path / 'nope'}: no such directory"),
        "no runs": ([str(tmp_path / "empty"), *m], f"error: {tmp_path / 'empty'}: no runs in it"),
        "two groups": ([a, str(tmp_path / "b"), *m],
                       "error: runs of different figures mixed: W&B group fig3a_box"),
        "two envs": ([a, str(tmp_path / "c"), *m], "error: runs of different figures mixed: env fetch_box"),
        "unlogged metric": ([a, "--metric", "eval/succes_rate"],
                            "error: --metric eval/succes_rate: no run logged it; logged: reward/extrinsic"),
        "unknown group-by": ([a, *m, "--group-by", "rewrd"], "error: --group-by rewrd: no run has it"),
        "no common frames": ([str(tmp_path / "d"), *m], "error: reward/extrinsic of method fig3a_box: seeds share no frames: one starts at 300"),
    }


@pytest.mark.parametrize("case", ["no such dir", "no runs", "two groups", "two envs", "unlogged metric",
                                  "unknown group-by", "no common frames"])
def test_bad_input_gets_one_line(tmp_path, case, capsys):
    """In this process; tests/test_cli.py runs one in a real process."""
    args, message = bad_inputs(tmp_path)[case]
    line = refused(plot.main, args, capsys)  # one line on stderr, nothing on stdout
    assert line.startswith(message), line


def test_allow_mixed_plots_two_figures_as_two_methods(tmp_path, capsys):
    args, _ = bad_inputs(tmp_path)["two envs"]
    assert "2 methods by env (fetch_box 1, fetch_sphere 1)" in plot_tool(capsys, *args, "--allow-mixed")


def test_tables_give_the_mean_of_the_last_five_evaluations(tmp_path):
    """Issue 26's goal reads a seed's mean deterministic evaluation success over its last five
    evaluations: seed 0 evaluated 6 times (the first, 1.0, is left out), seed 1 twice."""
    root = tmp_path / "screen"
    evals0 = [(100 * i, v) for i, v in enumerate([1.0, 0.0, 0.2, 0.4, 0.6, 0.8], start=1)]
    make_run(root / "0", {"reward/extrinsic": [0.0] * 4, "eval/success_rate": evals0}, reward="icm", seed=0)
    make_run(root / "1", {"reward/extrinsic": [0.0] * 4, "eval/success_rate": [(200, 0.5), (400, 0.1)]},
             reward="icm", seed=1)
    md = tmp_path / "t.md"
    plot.main([str(root), "--metric", "reward/extrinsic", "--table", str(md), "--per-run"])
    text = md.read_text()
    head, per_run = text.split("Per run")
    header, _, row = (line.split(" | ") for line in head.splitlines() if line.startswith("|"))  # one method
    assert row[header.index("eval/success_rate (last 5)")] == "0.35 [0.3, 0.4]"  # 0.4 and 0.3
    runs = [line.split(" | ") for line in per_run.splitlines() if line.startswith("|")][2:]
    col = next(line for line in per_run.splitlines() if line.startswith("| method |")).split(" | ").index(
        "eval/success_rate (last 5)")
    assert [r[col] for r in runs] == ["0.4", "0.3"]


def test_the_last_five_evaluations_are_the_scheduled_ones_not_a_stage_end_s(tmp_path):
    """A staged job (stages at 250k of a 100k schedule, 3,000-frame batches) has the evaluations
    its stage ends added at 252k and 750k; the uninterrupted run has none there. The last five
    are 600k-1M's as declared (not 702k-1M's), and a read at the stage itself keeps its end."""
    from empower_rl.analysis import verdict

    frames = [102_000, 201_000, 252_000, 300_000, 402_000, 501_000, 600_000, 702_000, 750_000, 801_000, 900_000,
              1_002_000]
    values = [0.0, 0.0, 0.9, 0.0, 0.0, 0.0, 0.2, 0.4, 1.0, 0.6, 0.8, 1.0]
    config = {"evaluation": {"every_frames": 100_000}, "collector": {"frames_per_batch": 3000}}
    run = make_run(tmp_path / "staged" / "0", {"reward/extrinsic": [0.0] * 4,
                                               "eval/success_rate": list(zip(frames, values))}, config=config)
    loaded = Run.load(run)
    assert plot.last_evals(loaded) == pytest.approx((0.2 + 0.4 + 0.6 + 0.8 + 1.0) / 5)
    assert verdict.tail_mean(loaded, plot.EVAL, 1_002_000, last=5) == pytest.approx(0.6)
    assert plot.last_evals(loaded, max_frames=252_000) == pytest.approx(0.3)  # the stage's own end: 0, 0, 0.9
    assert list(plot.scheduled(loaded, plot.EVAL)[0]) == [f for f in frames if f not in (252_000, 750_000)]
    plain = Run.load(make_run(tmp_path / "plain" / "0", {"eval/success_rate": list(zip(frames, values))}))
    assert plot.last_evals(plain) == pytest.approx((0.4 + 1.0 + 0.6 + 0.8 + 1.0) / 5)  # no schedule known: all
