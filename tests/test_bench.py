"""The pipeline benchmark runs its sections and writes its JSON (it prints rates; nothing here
asserts a time)."""

from __future__ import annotations

import json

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
