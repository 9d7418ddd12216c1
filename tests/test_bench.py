"""The pipeline benchmark runs its sections and writes its JSON (it prints rates; nothing here
asserts a time)."""

from __future__ import annotations

import json

import pytest

from empower_rl.analysis import bench


def test_envs_section_runs_and_writes_json(tmp_path, capsys):
    out = tmp_path / "bench.json"
    bench.main(["--sections", "envs", "--envs", "2", "--steps", "3", "--rounds", "1", "--cores", "2", "--json", str(out)])
    data = json.loads(out.read_text())
    rows = data["rates"]["envs"]
    assert set(rows) == {"physics limit (2 threads)", "mujoco.rollout (2 threads)", "gymnasium backend",
                         "batched backend, 1 thread", "batched backend, 2 threads"}
    assert all(len(v) == 1 and v[0] > 0 for v in rows.values())
    table = capsys.readouterr().out
    assert "| envs | physics limit (2 threads) |" in table and "| 1.00 |" in table


@pytest.mark.slow  # five tiny training runs, ~40 s
def test_sac_section_runs_each_schedule_beside_ppo_and_breaks_a_batch_down(tmp_path, capsys):
    out = tmp_path / "bench.json"
    bench.main(["--env", "fetch_sphere", "--sections", "sac", "--rounds", "1", "--sac-frames", "300",
                "--frames", "200", "--sac-overrides", "debug=tiny", "--json", str(out)])
    data = json.loads(out.read_text())
    rows = data["rates"]["sac"]
    assert list(rows) == ["SAC, reward_train=sample", "SAC, reward_train=batch",
                          "PPO, reward=empowerment_icm (the default job's algorithm)"]
    assert all(len(v) == 1 and v[0] > 0 for v in rows.values())
    phases = data["sac_phases"]
    assert phases["SAC, reward_train=sample"][0]["reward_train"] > 0
    assert all(phases[k][0]["policy_update"] > 0 and phases[k][0]["recompute"] > 0 for k in phases)
    printed = capsys.readouterr().out
    assert "of PPO's rate" in printed and "| SAC, reward_train=batch |" in printed


def test_sac_variants_name_their_rows_by_their_overrides():
    rows = bench.sac_section("fetch_sphere", 300, 200, {}, ["algorithm.reward_train=batch",
                             "algorithm.reward_train=batch algorithm.loss_impl=lean update_threads=2"], ["debug=tiny"])
    assert list(rows) == ["SAC, reward_train=batch", "SAC, reward_train=batch, loss_impl=lean, update_threads=2",
                          "PPO, reward=empowerment_icm (the default job's algorithm)"]


def test_phase_table_shares_the_every_batch_phases_and_lists_the_sporadic_ones_apart():
    """Columns in the order the phases run (empower_rl/timing.py), those a run never logged left
    out; the total is theirs with ``other``; a checkpoint is seconds each, not a share."""
    runs = {"PPO": [{"collect": 2.0, "reward_compute": 0.5, "reward_train": 1.0, "policy_update": 0.4,
                     "other": 0.1, "batch": 4.3, "update": 2.0, "frames_per_s": 700.0, "checkpoint (each)": 0.3}]}
    lines = bench.phase_table(runs).splitlines()
    assert lines[1] == "|---|---|---|---|---|---|---|---|"
    assert lines[0] == ("| run | collect | reward_compute | reward_train | policy_update | other | total s/batch "
                        "| checkpoint (each) s |")
    assert lines[2] == "| PPO | 2.00 (50 %) | 0.50 (12 %) | 1.00 (25 %) | 0.40 (10 %) | 0.10 (2 %) | 4.00 | 0.30 |"
