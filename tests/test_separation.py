"""analysis.separation: AUC by hand, and the report on a tiny trained run."""

from __future__ import annotations

import pytest
import torch

from empower_rl.analysis import separation


def test_auc_counts_pairs_and_ties():
    assert separation.auc(torch.tensor([3.0, 4.0]), torch.tensor([1.0, 2.0])) == 1.0
    assert separation.auc(torch.tensor([1.0]), torch.tensor([2.0])) == 0.0
    # pos {1, 3} vs neg {1, 2}: pairs (1>1 tie: 0.5), (1>2: 0), (3>1: 1), (3>2: 1) -> 2.5 / 4
    assert separation.auc(torch.tensor([1.0, 3.0]), torch.tensor([1.0, 2.0])) == pytest.approx(0.625)
    assert separation.auc(torch.tensor([]), torch.tensor([1.0])) != separation.auc(torch.tensor([]), torch.tensor([1.0]))


def test_report_on_a_tiny_empowerment_icm_run(tiny_run, capsys):
    # the session's tiny run (tests/conftest.py): the default reward, empowerment_icm
    assert separation.main([str(tiny_run), "--episodes", "2", "--scripted", "1", "--per-step"]) == 0
    out = capsys.readouterr().out
    assert "at 200 frames (fetch_box)" in out
    for name in ("icm", "empowerment", "w_icm", "scripted lift (n=", "r_i (mixed)", "std, still"):
        assert f"| {name}" in out or name in out
    steps = [line for line in out.splitlines() if line.startswith("| ") and line.split("|")[1].strip().isdigit()]
    assert [int(line.split("|")[1]) for line in steps] == list(range(50))  # one row per step of the episode
    assert all(0.0 <= float(line.split("|")[2]) <= 1.0 for line in steps)  # w_icm is a weight


def test_run_without_a_checkpoint_is_one_line(tmp_path, capsys):
    assert separation.main([str(tmp_path)]) == 2
    assert "no checkpoint" in capsys.readouterr().err
