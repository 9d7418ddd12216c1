"""One real process per command-line entry point: bad input exits with status 2, one line on
stderr naming it, nothing written. The other refusals of each entry run in this process, from
the tables of its own tests (test_bad_config.py, test_cost.py, test_plot.py, test_video.py,
test_skills.py), through the same ``main(argv)`` (train.py: ``empower_rl.app.refuse_bad_input``)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.cli

#: (the command after ``python``, its bad arguments, what the one line must contain); {out} is
#: a path the entry must not create
ENTRIES = [
    (["train.py"], ["env=fetch_bx", "hydra.run.dir={out}"], "env=fetch_bx: no such env; choose one of"),
    (["-m", "empower_rl.analysis.cost"], ["--rate", "*=-3", "--out", "{out}"], "--rate *=-3: expected KIND_PATTERN=FRAMES_PER_S"),
    (["-m", "empower_rl.analysis.plot"], ["{out}", "--metric", "reward/extrinsic"], "{out}: no such directory"),
    (["-m", "empower_rl.analysis.video"], ["{out}", "--out", "{out}/v"], "{out}: no such run directory"),
    (["-m", "empower_rl.analysis.skills"], ["{out}", "--out", "{out}/s"], "{out}: no such run directory"),
]


@pytest.mark.parametrize("entry,args,message", ENTRIES, ids=[entry[-1] for entry, _, _ in ENTRIES])
def test_bad_input_exits_2_with_one_line_on_stderr(tmp_path, entry, args, message):
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, *entry, *(a.format(out=out) for a in args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: ") and message.format(out=out) in lines[0], done.stderr
    assert done.stdout == "" and not out.exists()
