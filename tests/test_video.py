"""analysis.video renders a trained run's deterministic policy: GIFs and a contact sheet;
bad input gets one line and writes nothing."""

from __future__ import annotations

import subprocess
import sys

import imageio.v3 as iio
import pytest

from .conftest import ROOT, TINY


@pytest.mark.slow
def test_video_of_a_trained_run_writes_gifs_and_a_contact_sheet(make_cfg, tmp_path):
    from empower_rl.analysis import video
    from empower_rl.train import run

    run_dir = tmp_path / "run"
    run(make_cfg(*TINY), run_dir=run_dir)
    out = tmp_path / "out" / "tiny"
    video.main([str(run_dir), "--episodes", "2", "--columns", "3", "--size", "64", "--out", str(out)])
    gif = iio.imread(tmp_path / "out" / "tiny_ep0.gif")
    assert gif.shape[0] == 51 and gif.shape[1:3] == (64, 64)  # reset + 50 steps of the episode
    assert (tmp_path / "out" / "tiny_ep1.gif").exists()
    sheet = iio.imread(tmp_path / "out" / "tiny_sheet.png")
    assert sheet.ndim == 3 and sheet.shape[0] > 100 and sheet.std() > 5
    video.main([str(run_dir), "--episodes", "1", "--columns", "2", "--size", "32"])  # no --out: next to the run
    assert (run_dir / "videos" / "policy_200_ep0.gif").exists() and (run_dir / "videos" / "policy_200_sheet.png").exists()


@pytest.mark.parametrize("args,message", [
    (["{tmp}/none"], "no such run directory"),
    (["{tmp}"], "no checkpoint (checkpoints/last.pt)"),
    (["{tmp}", "--episodes", "0"], "--episodes=0 --columns=8: both must be >= 1"),
])
def test_video_bad_input_gets_one_line(tmp_path, args, message):
    out = tmp_path / "out" / "x"
    proc = subprocess.run([sys.executable, "-m", "empower_rl.analysis.video", *[a.format(tmp=tmp_path) for a in args],
                           "--out", str(out)], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert lines[-1].startswith("error: ") and message in lines[-1], proc.stderr
    assert not out.parent.exists()


@pytest.mark.slow
def test_a_checkpoint_of_an_older_module_layout_is_one_line(make_cfg, tmp_path):
    import torch

    from empower_rl.analysis import video
    from empower_rl.train import run

    run(make_cfg(*TINY), run_dir=tmp_path)
    last = tmp_path / "checkpoints" / "last.pt"
    state = torch.load(last, weights_only=False)
    key = next(k for k in state["algorithm"] if k.endswith(".weight"))
    state["algorithm"][key + "_old"] = state["algorithm"].pop(key)
    torch.save(state, last)
    with pytest.raises(video.VideoError, match=r"the checkpoint's algorithm state does not fit this code's algorithm: keys 1 missing .*"
                       r"analyse it with the code it was trained with"):
        video.load_policy(tmp_path)
