"""analysis.video renders a trained run's deterministic policy: GIFs and a contact sheet;
bad input gets one line and writes nothing."""

from __future__ import annotations

import imageio.v3 as iio
import pytest

from empower_rl.analysis import runs, video

from .conftest import copy_run, refused


def test_video_of_a_trained_run_writes_gifs_and_a_contact_sheet(tiny_run, tmp_path):
    out = tmp_path / "out" / "tiny"
    video.main([str(tiny_run), "--episodes", "2", "--columns", "3", "--size", "64", "--out", str(out)])
    gif = iio.imread(tmp_path / "out" / "tiny_ep0.gif")
    assert gif.shape[0] == 51 and gif.shape[1:3] == (64, 64)  # reset + 50 steps of the episode
    assert (tmp_path / "out" / "tiny_ep1.gif").exists()
    sheet = iio.imread(tmp_path / "out" / "tiny_sheet.png")
    assert sheet.ndim == 3 and sheet.shape[0] > 100 and sheet.std() > 5
    run_dir = copy_run(tiny_run, tmp_path / "run")  # no --out: it writes next to the run
    video.main([str(run_dir), "--episodes", "1", "--columns", "2", "--size", "32"])
    assert (run_dir / "videos" / "policy_200_ep0.gif").exists() and (run_dir / "videos" / "policy_200_sheet.png").exists()


@pytest.mark.parametrize("args,message", [
    (["{tmp}/none"], "no such run directory"),
    (["{tmp}"], "no checkpoint (checkpoints/last.pt)"),
    (["{tmp}", "--episodes", "0"], "--episodes=0 --columns=8: both must be >= 1"),
])
def test_video_bad_input_gets_one_line(tmp_path, args, message, capsys):
    out = tmp_path / "out" / "x"
    assert message in refused(video.main, [*[a.format(tmp=tmp_path) for a in args], "--out", str(out)], capsys)
    assert not out.parent.exists()


def test_a_checkpoint_of_an_older_module_layout_is_one_line(tiny_run, tmp_path):
    import torch

    run_dir = copy_run(tiny_run, tmp_path / "run")
    last = run_dir / "checkpoints" / "last.pt"
    state = torch.load(last, weights_only=False)
    key = next(k for k in state["algorithm"] if k.endswith(".weight"))
    state["algorithm"][key + "_old"] = state["algorithm"].pop(key)
    torch.save(state, last)
    with pytest.raises(runs.RunError, match=r"the checkpoint's algorithm state does not fit this code's algorithm: keys 1 missing .*"
                       r"analyse it with the code it was trained with"):
        runs.load_run(run_dir)


def test_a_run_without_an_intact_checkpoint_is_one_line(tiny_run, tmp_path):
    """Both checkpoints damaged: the tools' loader says so in one line (RunError), not with
    checkpoint.load's traceback, and without the older-code hint."""
    run_dir = copy_run(tiny_run, tmp_path / "run")
    for name in ("last.pt", "previous.pt"):
        path = run_dir / "checkpoints" / name
        if path.exists():
            path.write_bytes(b"not a checkpoint")
    with pytest.raises(runs.RunError) as err:
        runs.load_run(run_dir)
    assert "\n" not in str(err.value) and "checkpoint" in str(err.value)
    assert "trained with" not in str(err.value)
