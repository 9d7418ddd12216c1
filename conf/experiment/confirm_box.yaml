# @package _global_
# Issue 26's confirmation on Fetch box lifting (docs/results/screen_box.md, "Confirmation"): the
# screen's two best arms beside ICM and Disagreement, on one frozen commit, 5 seeds x 2M frames,
# every job reaching each stage before any goes further. Evaluation also scores sampled actions
# (evaluation.sampled: its own generator, training unchanged). Declared readouts: deterministic
# evaluation success over the last five evaluations (1.6M-2M), per seed and mean with a 95 %
# bootstrap CI of (best arm - best baseline); lift reward per step, grasp and contact over the last
# 10 % of frames; eval/sampled/success_rate.
#   python -m empower_rl.analysis.staged confirm_box --root $HOME/runs/confirm_box \
#       --stages 500000,1000000,1500000,2000000 --parallel 2 -- logger=csv progress=false
#   python -m empower_rl.analysis.plot $HOME/runs/confirm_box --group-by preset --metric eval/success_rate \
#       --metric reward/extrinsic --out confirm_box.png --table confirm_box.md --per-run
#   python -m empower_rl.analysis.verdict $HOME/runs/confirm_box --candidates cal_batch_critic,cal_stagger \
#       --baselines icm,disagreement --budget 2000000     # the claims, holds / does not hold (interim below 2M)
defaults:
  - override /env: fetch_box
collector:
  total_frames: 2000000
evaluation:
  sampled: true
logger:
  group: confirm_box   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/confirm_box/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      preset: cal_batch_critic,cal_stagger,icm,disagreement
      seed: range(5)
