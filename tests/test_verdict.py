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
            steps = [(f, (lift or {}).get(method, 0.01)) for f in range(3000, until + 1, 3000)]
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
                       "--max-frames", 1_000_000)
    c = claims(out)
    # cut at 1M: the last five evaluations are 600k-1M, all 0.0; neither verdict is given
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
    (["--candidates", "good", "--baselines", "icm", "--max-frames", "50000"], "good: no eval/success_rate logged by"),
])
def test_bad_input_is_one_line(tmp_path, capsys, args, says):
    root = confirmation(tmp_path, {"good": [1.0] * 5, "icm": [0.0] * 5})
    line = refused(verdict.main, [str(root), *args, "--budget", "2000000"], capsys)
    assert says in line, line
