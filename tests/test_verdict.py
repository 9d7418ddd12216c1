"""analysis.verdict on synthetic confirmations with known per-seed evaluations: the seeds
counted, the arm chosen, the bootstrap interval and the words of each claim are the ones worked
out by hand, an interim stage never reads as a verdict, and bad input gets one line."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from empower_rl.analysis import verdict

from .conftest import refused
from .test_plot import make_run

EVALS = [100_000 * k for k in range(1, 21)]  # 100k ... 2M, as evaluation.every_frames


def confirmation(root: Path, finals: dict[str, list[float]], *, until: int = 2_000_000,
                 early: float = 0.0, lift: dict[str, float] | None = None) -> Path:
    """One run per (method, seed): evaluation success ``early`` up to 1.5M, then the method's
    per-seed final value at 1.6M-2M (the last five evaluations); lift reward per step constant."""
    for method, values in finals.items():
        for seed, final in enumerate(values):
            evals = [(f, early if f <= 1_500_000 else final) for f in EVALS if f <= until]
            per_step = (lift or {}).get(method, 0.01)
            per_step = per_step[seed] if isinstance(per_step, list) else per_step  # a value per seed, or one for all
            steps = [(f, per_step) for f in range(3000, until + 1, 3000)]
            make_run(root / f"{method}-s{seed}", {"eval/success_rate": evals, "reward/extrinsic": steps},
                     reward=method, seed=seed, group="confirm_box")
    return root


def verdict_tool(capsys, *args) -> str:
    capsys.readouterr()
    verdict.main([str(a) for a in args])
    return capsys.readouterr().out


def claims(out: str) -> dict[str, str]:
    return {line.split(":")[0][2:]: line for line in out.splitlines() if line.startswith("- claim")}


def test_a_confirmation_that_holds_and_one_that_does_not_by_hand(tmp_path, capsys):
    root = confirmation(tmp_path, {"good": [0.9, 0.8, 0.7, 0.6, 0.1], "fair": [0.6, 0.6, 0.1, 0.0, 0.0],
                                   "icm": [0.2, 0.0, 0.1, 0.4, 0.0], "dis": [0.3, 0.3, 0.0, 0.0, 0.2]})
    out = verdict_tool(capsys, root, "--candidates", "fair,good", "--baselines", "icm,dis", "--budget", 2_000_000)
    assert "- chosen arm: **good** (mean evaluation success fair 0.26, good 0.62)" in out
    c = claims(out)
    # good: 4 of 5 seeds >= 0.5 (0.6 counts); fair: 2 of 5
    assert "**holds**: 4 of 5 seeds with evaluation success >= 0.5 (needs 4)" in c["claim 1, good lifts"]
    assert "**does not hold**: 2 of 5 seeds" in c["claim 1, fair lifts"]
    # good 0.62 against icm 0.14, dis 0.16: best baseline dis; the CI is difference_ci's, above 0
    lo, hi = verdict.difference_ci(np.array([0.9, 0.8, 0.7, 0.6, 0.1]), np.array([0.3, 0.3, 0.0, 0.0, 0.2]))
    assert lo > 0
    assert (f"**holds**: 0.62 against icm 0.14, dis 0.16; good - dis = +0.46, 95 % CI [{lo:+.3g}, {hi:+.3g}]"
            in c["claim 2, good beats the baselines"])
    assert "**does not hold**" in c["claim 2, fair beats the baselines"]  # 0.26 above both, but its CI reaches below 0
    assert out.index("claim 1, good") < out.index("claim 1, fair")  # the chosen arm first
    # the per-seed table: each run's last five evaluations, and the method's mean
    assert "| good | 3 | 2,000,000 | 0.6 |" in out and "| good mean | 5 seeds | | 0.62 |" in out


def test_a_higher_threshold_or_more_seeds_needed_turns_the_verdict(tmp_path, capsys):
    root = confirmation(tmp_path, {"good": [0.9, 0.8, 0.7, 0.6, 0.1], "icm": [0.0] * 5})
    base = [root, "--candidates", "good", "--baselines", "icm", "--budget", 2_000_000]
    assert "**holds**: 4 of 5" in claims(verdict_tool(capsys, *base))["claim 1, good lifts"]
    assert "**does not hold**: 3 of 5" in claims(verdict_tool(capsys, *base, "--success", 0.65))["claim 1, good lifts"]
    assert "**does not hold**: 4 of 5 seeds with evaluation success >= 0.5 (needs 5)" in claims(
        verdict_tool(capsys, *base, "--seeds-needed", 5))["claim 1, good lifts"]


def test_an_interim_stage_is_never_a_verdict_and_reads_only_frames_below_the_cut(tmp_path, capsys):
    root = confirmation(tmp_path, {"good": [1.0] * 5, "icm": [0.0] * 5}, early=0.0)
    out = verdict_tool(capsys, root, "--candidates", "good", "--baselines", "icm", "--budget", 2_000_000,
                       "--at", 1_000_000)
    c = claims(out)
    # read at 1M: the last five evaluations are 600k-1M, all 0.0; neither verdict is given
    assert "interim at 1,000,000 of 2,000,000 frames: **so far not met**: 0 of 5" in c["claim 1, good lifts"]
    assert "holds" not in out
    # runs that have not reached the budget: interim too, even with every seed lifting
    short = confirmation(tmp_path / "short", {"good": [1.0] * 5, "icm": [0.0] * 5}, until=1_600_000, early=1.0)
    c = claims(verdict_tool(capsys, short, "--candidates", "good", "--baselines", "icm", "--budget", 2_000_000))
    assert "interim at 1,600,000 of 2,000,000 frames: **so far met**: 5 of 5" in c["claim 1, good lifts"]


def test_ties_in_evaluation_success_are_broken_by_lift_reward(tmp_path, capsys):
    root = confirmation(tmp_path, {"a": [0.5] * 3, "b": [0.5] * 3, "icm": [0.0] * 3}, lift={"a": 0.1, "b": 0.3})
    out = verdict_tool(capsys, root, "--candidates", "a,b", "--baselines", "icm", "--budget", 2_000_000,
                       "--seeds-needed", 2)
    assert "- chosen arm: **b**" in out


def test_difference_ci_matches_the_exact_bootstrap_distribution():
    a, b = np.array([0.0, 1.0, 3.0]), np.array([0.0, 0.5, 2.0])
    exact = [np.mean(x) - np.mean(y) for x in itertools.product(a, repeat=3) for y in itertools.product(b, repeat=3)]
    np.testing.assert_allclose(verdict.difference_ci(a, b, resamples=40_000), np.percentile(exact, [2.5, 97.5]),
                               atol=0.05)
    assert verdict.difference_ci(np.array([1.0, 1.0]), np.array([0.0, 0.0])) == (1.0, 1.0)


@pytest.mark.parametrize("args, says", [
    (["--candidates", "nope", "--baselines", "icm"], "--candidates: no method nope; methods: good, icm"),
    (["--candidates", "good", "--baselines", "good"], "--candidates and --baselines share good"),
    (["--candidates", " , ", "--baselines", "icm"], "--candidates ' , ': name one method or more"),
    (["--candidates", "good", "--baselines", "icm", "--success", "50"], "--success 50.0: a success rate, in [0, 1]"),
    (["--candidates", "good", "--baselines", "icm", "--seeds-needed", "6"], "--seeds-needed 6: between 1 and"),
    (["--candidates", "good", "--baselines", "icm", "--at", "3000000"], "--at 3e+06: frames above 0, at most --budget"),
    (["--candidates", "good", "--baselines", "icm", "--at", "0"], "--at 0: frames above 0"),
])
def test_bad_input_is_one_line(tmp_path, capsys, args, says):
    root = confirmation(tmp_path, {"good": [1.0] * 5, "icm": [0.0] * 5})
    line = refused(verdict.main, [str(root), *args, "--budget", "2000000"], capsys)
    assert says in line, line


def test_a_budget_of_no_frames_is_one_line(tmp_path, capsys):
    root = confirmation(tmp_path, {"good": [1.0] * 5, "icm": [0.0] * 5})
    for budget in ("0", "-1", "nan"):
        argv = [str(root), "--candidates", "good", "--baselines", "icm", "--budget", budget]
        line = refused(verdict.main, argv, capsys)
        assert f"--budget {float(budget):g}: frames, above 0" in line, line


def ending_at(root: Path, finals: dict[str, list[float]], *, end: int = 2_001_000, lift_end: int | None = None,
              lift: dict[str, float | None] | None = None, sampled: dict[str, float] | None = None,
              first: int = 0) -> Path:
    """Runs as train.py leaves them at total_frames=2M in batches of 3000: evaluations every
    ~100k and at the last batch, ``end`` (2,001,000); success 0 before the last five, then the
    seed's final value (seeds numbered from ``first``); lift reward to ``lift_end`` (default
    ``end``), none for a method whose ``lift`` is None."""
    for method, values in finals.items():
        for seed, final in enumerate(values, start=first):
            frames = [f for f in (-(-100_000 * k // 3000) * 3000 for k in range(1, 21)) if f < end] + [end]
            evals = [(f, 0.0 if i < len(frames) - 5 else final) for i, f in enumerate(frames)]
            metrics = {"eval/success_rate": evals}
            if (lift or {}).get(method, 0.01) is not None:
                metrics["reward/extrinsic"] = [(f, (lift or {}).get(method, 0.01))
                                               for f in range(3000, (lift_end or end) + 1, 3000)]
            if method in (sampled or {}):
                metrics["eval/sampled/success_rate"] = [(f, sampled[method]) for f, _ in evals]
            make_run(root / f"{method}-s{seed}", metrics, reward=method, seed=seed, group="confirm_box")
    return root


def test_the_verdict_reads_the_evaluation_at_the_budget_or_stays_interim(tmp_path, capsys):
    root = ending_at(tmp_path, {"good": [1.0] * 5, "icm": [0.0] * 5})
    base = [root, "--candidates", "good", "--baselines", "icm", "--budget", 2_000_000]
    # the last evaluation is at 2,001,000 (the batch past 2M): read at the budget, or --at it, it is the verdict
    for at in ([], ["--at", 2_000_000]):
        assert "lifts: **holds**: 5 of 5" in claims(verdict_tool(capsys, *base, *at))["claim 1, good lifts"]
    # read at an earlier stage: the evaluation at or past 1.9M is 1,902,000's, interim
    out = verdict_tool(capsys, *base, "--at", 1_900_000)
    assert "interim at 1,902,000 of 2,000,000 frames" in claims(out)["claim 1, good lifts"]
    assert "holds" not in out


def test_a_run_trained_past_the_budget_is_read_at_the_budget(tmp_path, capsys):
    for method in ("good", "icm"):  # evaluations every 100k to 3M: good's success 0 to 2M, 1.0 after
        for seed in range(5):
            evals = [(f, float(method == "good" and f > 2_000_000)) for f in range(100_000, 3_000_001, 100_000)]
            make_run(tmp_path / f"{method}-s{seed}", {"eval/success_rate": evals}, reward=method, seed=seed,
                     group="confirm_box")
    root = tmp_path
    out = verdict_tool(capsys, root, "--candidates", "good", "--baselines", "icm", "--budget", 2_000_000)
    assert "**does not hold**: 0 of 5" in claims(out)["claim 1, good lifts"]
    assert "| good | 0 | 2,000,000 | 0 |" in out
    out = verdict_tool(capsys, root, "--candidates", "good", "--baselines", "icm", "--budget", 3_000_000)
    assert "**holds**: 5 of 5" in claims(out)["claim 1, good lifts"]


def test_a_run_without_evaluations_is_one_line(tmp_path, capsys):
    root = confirmation(tmp_path, {"good": [1.0] * 2, "icm": [0.0] * 2})
    make_run(root / "icm-s9", {"reward/extrinsic": [(3000, 0.0)]}, reward="icm", seed=9, group="confirm_box")
    line = refused(verdict.main, [str(root), "--candidates", "good", "--baselines", "icm", "--budget", "2000000",
                                  "--seeds-needed", "2"], capsys)
    assert "icm: no eval/success_rate logged by icm-s9" in line, line


def test_one_short_seed_or_an_evaluation_not_yet_written_keeps_it_interim(tmp_path, capsys):
    args = ["--candidates", "good", "--baselines", "icm", "--budget", 2_000_000]
    root = ending_at(tmp_path / "long", {"good": [1.0] * 5, "icm": [0.0] * 4})
    ending_at(tmp_path / "long", {"icm": [0.0]}, end=1_596_000, first=4)  # icm seed 4 still training, at 1.6M
    out = verdict_tool(capsys, root, *args)
    assert "interim at 1,596,000 of 2,000,000 frames: **so far met**: 5 of 5" in claims(out)["claim 1, good lifts"]
    assert "holds" not in out
    # reward/extrinsic written at 2,001,000, the evaluation of that batch not yet: the readouts are 1,902,000's
    root = ending_at(tmp_path / "behind", {"good": [1.0] * 5, "icm": [0.0] * 5}, end=1_902_000, lift_end=2_001_000)
    out = verdict_tool(capsys, root, *args)
    assert "interim at 1,902,000 of 2,000,000 frames" in claims(out)["claim 1, good lifts"] and "holds" not in out


def test_a_tie_within_float_rounding_goes_to_the_lift_reward(tmp_path, capsys):
    # 0.1 + 0.2 + 0.3 != 0.3 + 0.2 + 0.1 in floats: the same mean success, 0.2, for both
    root = ending_at(tmp_path, {"a": [0.1, 0.2, 0.3], "b": [0.3, 0.2, 0.1], "icm": [0.0] * 3},
                     lift={"a": 0.1, "b": 0.3})
    assert np.mean([0.1, 0.2, 0.3]) > np.mean([0.3, 0.2, 0.1])  # what the tie has to see through
    out = verdict_tool(capsys, root, "--candidates", "a,b", "--baselines", "icm", "--budget", 2_000_000,
                       "--seeds-needed", 1)
    assert "- chosen arm: **b**" in out


def test_a_method_without_lift_reward_or_sampled_evaluations_loses_a_tie_quietly(tmp_path, capsys):
    root = ending_at(tmp_path, {"a": [0.5] * 3, "b": [0.5] * 3, "icm": [0.0] * 3}, lift={"a": None, "b": 0.001},
                     sampled={"b": 0.4})
    out = verdict_tool(capsys, root, "--candidates", "a,b", "--baselines", "icm", "--budget", 2_000_000,
                       "--seeds-needed", 2)
    assert "- chosen arm: **b**" in out
    assert capsys.readouterr().err == ""  # no numpy warning of an empty mean
    # the table: a's lift and both sampled columns of a say "–"; b's sampled success its value
    assert "| a | 0 | 2,001,000 | 0.5 | – | – | – |" in out
    assert "| a mean | 3 seeds | | 0.5 | – | – | – |" in out
    assert "| b | 0 | 2,001,000 | 0.5 | 0.4 | 0.001 | – |" in out


def test_one_seed_has_no_interval_and_cannot_beat_the_baselines(tmp_path, capsys):
    root = ending_at(tmp_path, {"good": [1.0], "icm": [0.0]})
    out = verdict_tool(capsys, root, "--candidates", "good", "--baselines", "icm", "--budget", 2_000_000,
                       "--seeds-needed", 1)
    assert "**does not hold**: 1 against icm 0; good - icm = +1, no 95 % CI" in claims(out)[
        "claim 2, good beats the baselines"]
    assert all(np.isnan(verdict.difference_ci(np.array([1.0]), np.array([0.0, 0.5]))))


def test_a_method_named_twice_is_one_and_mixed_figures_need_allow_mixed(tmp_path, capsys):
    root = ending_at(tmp_path, {"good": [1.0] * 2, "icm": [0.0] * 2})
    args = [root, "--candidates", "good,good", "--baselines", "icm", "--budget", 2_000_000, "--seeds-needed", 2]
    assert len(claims(verdict_tool(capsys, *args))) == 2
    make_run(root / "other", {"eval/success_rate": [(2_001_000, 0.0)]}, reward="icm", seed=9, group="other")
    assert "runs of different figures mixed" in refused(verdict.main, list(map(str, args)), capsys)
    # together: icm's two seeds and the other figure's
    assert "| icm mean | 3 seeds" in verdict_tool(capsys, *args, "--allow-mixed", "--group-by", "reward")


def test_the_papers_lift_reward_readout_is_printed_beside_the_claims_with_its_interval(tmp_path, capsys):
    lift = {"good": [0.3, 0.2, 0.4], "icm": [0.1, 0.0, 0.2], "dis": [0.0, 0.0, 0.01]}
    root = confirmation(tmp_path, {"good": [0.0] * 3, "icm": [0.0] * 3, "dis": [0.0] * 3}, lift=lift)
    out = verdict_tool(capsys, root, "--candidates", "good", "--baselines", "icm,dis", "--budget", 2_000_000,
                       "--seeds-needed", 2)
    line = next(x for x in out.splitlines() if x.startswith("- the paper's readout, good"))
    lo, hi = verdict.difference_ci(np.array(lift["good"]), np.array(lift["icm"]))  # icm: the baseline with the most
    assert lo > 0
    assert line.endswith(f"0.3 against icm 0.1, dis 0.00333; good - icm = +0.2, 95 % CI [{lo:+.3g}, {hi:+.3g}]"), line
    assert "holds" not in line and "met" not in line  # a readout, not a verdict
    assert "**does not hold**: 0 of 3" in claims(out)["claim 1, good lifts"]  # the claims are as before
