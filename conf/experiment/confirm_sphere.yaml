# @package _global_
# Issue 26's comparison on Fetch lifting a sphere (it rolls away when novelty is the only drive): the arm the box
# screen chose (preset=cal_batch_critic, the default job) beside ICM and Disagreement, on one
# frozen commit, 3 seeds x 1M frames, every job reaching each stage before any goes further.
# Declared readouts (as confirm_box's): deterministic evaluation success over the last five
# evaluations (600k-1M), per seed and mean; the claim: the chosen arm lifts (>= 0.5) in >= 2 of
# 3 seeds with ICM and Disagreement below it in mean success; lift reward per step, grasp and
# contact over the last 10 % of frames; eval/sampled/success_rate.
#   python -m empower_rl.analysis.staged confirm_sphere --root $HOME/runs/confirm_sphere \
#       --stages 250000,500000,750000,1000000 --parallel 2 -- logger=csv progress=false
#   python -m empower_rl.analysis.verdict $HOME/runs/confirm_sphere --candidates cal_batch_critic \
#       --baselines icm,disagreement --budget 1000000 --seeds-needed 2
defaults:
  - override /env: fetch_sphere
collector:
  total_frames: 1000000
  exact_resume: true   # a job resumed at a stage boundary or after a stop trains as the uninterrupted job
                       # (its evaluations too, since 662ff6b: docs/usage.md)
evaluation:
  sampled: true
logger:
  group: confirm_sphere   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/confirm_sphere/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      preset: cal_batch_critic,icm,disagreement
      seed: range(3)
