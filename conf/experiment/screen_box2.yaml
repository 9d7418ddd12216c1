# @package _global_
# Issue 26's second screening round on Fetch box lifting (docs/results/screen_box.md, "A second
# round"): the critic's start and its data, each against preset=cal_batch re-run on the same
# commit, x 3 seeds x 500k frames, all arms reaching 250k before any goes on.
#   python -m empower_rl.analysis.staged screen_box2 --root $HOME/runs/screen_box2 --stages 250000,500000 \
#       --parallel 2 -- logger=csv progress=false checkpoint_every_frames=50000
defaults:
  - override /env: fetch_box
collector:
  total_frames: 500000
logger:
  group: screen_box2   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/screen_box2/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      preset: cal_batch,cal_batch_centered,cal_batch_warm,cal_batch_replay
      seed: range(3)
