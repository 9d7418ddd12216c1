"""analysis.behaviour: its readouts on a rollout whose answers are counted by hand, the report
on the session's tiny run (both modes, the same start states), and bad input in one line."""

from __future__ import annotations

import torch
from tensordict import TensorDict

from empower_rl.analysis import behaviour


def rollout() -> TensorDict:
    """Two envs x 4 steps; env 0's episode ends at step 2 (step 3 is a second episode's and is
    left out), env 1's at step 3."""
    done = torch.tensor([[0, 0, 1, 0], [0, 0, 0, 1]], dtype=torch.bool)[..., None]
    reward = torch.tensor([[0.0, 0.0, 0.0, 9.0], [0.0, 1.0, 2.0, 0.0]])[..., None]
    nxt = TensorDict({
        "done": done,
        "reward": reward,
        "episode_reward": reward.cumsum(1),
        "is_success": torch.tensor([[0, 0, 0, 1], [0, 1, 1, 1]], dtype=torch.bool)[..., None],
        "contact": torch.tensor([[1, 0, 0, 1], [1, 1, 1, 0]], dtype=torch.bool)[..., None],
        "grasp": torch.tensor([[0, 0, 0, 1], [0, 1, 1, 0]], dtype=torch.bool)[..., None],
        "object_height": torch.tensor([[0.0, 0.01, 0.0, 0.3], [0.0, 0.04, 0.06, 0.02]])[..., None],
    }, batch_size=[2, 4])
    action = torch.tensor([[[1.0, -1.0], [0.0, 0.0], [0.5, 0.0], [9.0, 9.0]],
                           [[-1.0, 1.0], [0.0, 1.0], [0.5, 1.0], [0.0, -1.0]]])
    return TensorDict({"action": action, "scale": torch.full_like(action, 0.25), "next": nxt}, batch_size=[2, 4])


def test_readouts_count_each_envs_first_episode_by_hand():
    rows = behaviour.readouts(rollout(), "is_success")
    # the episodes: env 0 steps 0-2, env 1 steps 0-3 (7 steps); env 0's reward 9 at step 3 is outside
    assert rows["success at the episode's end"] == "0.5"  # env 0 ends unsuccessful, env 1 successful
    assert rows["extrinsic return"] == "1.5"  # returns 0 and 3
    assert rows["episodes with lift reward"] == "1 of 2"
    assert rows["contact (fraction of steps)"] == f"{4 / 7:.3g}"  # env 0 step 0; env 1 steps 0-2
    assert rows["grasp (fraction of steps)"] == f"{2 / 7:.3g}"
    assert rows["object's highest point, median (m)"] == "0.01"  # tops 0.01 and 0.06: torch's lower median
    assert rows["episodes raising it 5 cm"] == "1 of 2"
    # action 0 over the 7 steps: (1 + 0 + 0.5 - 1 + 0 + 0.5 + 0) / 7; on the 4 contact steps: (1 - 1 + 0 + 0.5) / 4
    assert rows["action[0] mean"] == f"{1 / 7:+.3f}" and rows["action[0] mean on contact steps"] == "+0.125"
    assert rows["action[1] mean on contact steps"] == f"{(-1 + 1 + 1 + 1) / 4:+.3f}"
    assert rows["policy scale[1] mean"] == "0.250"


def test_the_raised_episodes_that_end_off_the_grasp_centre_are_counted_by_hand():
    td = rollout()
    # env 0's episode ends at step 2 (0.02 m off), env 1's at step 3 (0.015 m off); env 1 raised it 6 cm
    td["next", "grip_distance"] = torch.tensor([[0.0, 0.0, 0.02, 0.0], [0.0, 0.0, 0.0, 0.015]])[..., None]
    rows = behaviour.readouts(td, "is_success", grasp_distance=0.01)
    assert rows["gripper-to-object distance at the end, median (m)"] == "0.015"  # torch's lower median of 0.02, 0.015
    assert rows["of those, ending 1 cm or more off its centre"] == "1"  # env 1: raised, and 1.5 cm off
    assert behaviour.readouts(td, "is_success", grasp_distance=0.02)["of those, ending 2 cm or more off its centre"] == "0"
    assert "gripper-to-object distance at the end, median (m)" not in behaviour.readouts(td, "is_success")


def test_a_task_without_contacts_or_success_leaves_those_rows_out():
    td = rollout()
    for key in ("contact", "grasp", "object_height", "is_success"):
        del td["next", key]
    rows = behaviour.readouts(td, None)
    assert list(rows)[:2] == ["extrinsic return", "episodes with lift reward"]
    assert not any("contact" in r or "grasp" in r or "highest" in r for r in rows)


def test_report_on_the_tiny_run_plays_both_modes(tiny_run, capsys):
    assert behaviour.main([str(tiny_run), "--episodes", "3"]) == 0
    out = capsys.readouterr().out
    assert "at 200 frames (fetch_box), 3 episodes from the same start states (seed 0)" in out
    rows = {line.split("|")[1].strip(): line.split("|")[2:4] for line in out.splitlines() if line.startswith("| ")}
    assert rows["episodes with lift reward"][0].strip().endswith("of 3")
    # a Fetch lifting task: the reward's other condition, the gripper-to-box distance, in both columns
    assert all(float(v) > 0 for v in rows["gripper-to-object distance at the end, median (m)"])
    assert "of those, ending 1 cm or more off its centre" in rows
    # Fetch's 4 action dimensions, each with its mean, contact-step mean and scale, in both columns
    assert all(f"action[{k}] mean" in rows and f"policy scale[{k}] mean" in rows for k in range(4))
    assert all(v.strip() not in ("", "–") for v in rows["policy scale[3] mean"])
    # the deterministic episodes act with the mean, the sampled ones with draws around it: other actions
    assert rows["action[0] mean"][0] != rows["action[0] mean"][1]


def test_bad_input_is_one_line(tmp_path, tiny_run, capsys):
    assert behaviour.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "no checkpoint" in err[0]
    assert behaviour.main([str(tiny_run), "--episodes", "0"]) == 2
    assert capsys.readouterr().err.strip() == "error: --episodes 0: at least 1"
