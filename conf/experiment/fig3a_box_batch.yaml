# @package _global_
# Not a figure of the paper: Figure 3(a)'s Empowerment+ICM with the adaptive switch averaged
# over the whole batch (a phase switch, as the paper's text describes it) instead of per time
# step over the parallel envs (the paper's formula, the default). Measured in
# docs/results/diagnosis.md section 6: it lifts the box where the per-step switch does not.
# Same env, PPO, budget and W&B group as fig3a_box, so the two plot together:
#   python train.py -m experiment=fig3a_box_batch hydra.sweep.dir=$HOME/runs/fig3a_box_batch collector.total_frames=2000000 seed=0,1,2
#   python -m empower_rl.analysis.plot $HOME/runs/fig3a_box/*-s? $HOME/runs/fig3a_box_batch/*-s? \
#       --group-by reward --group-by reward.adaptive.average --metric eval/success_rate --out fig3a_batch.png
defaults:
  - override /env: fetch_box
  - override /reward: empowerment_icm
collector:
  total_frames: 5000000
logger:
  group: fig3a_box   # the same figure as fig3a_box: one more arm beside its four
hydra:
  sweep:
    dir: multirun/fig3a_box/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      reward.adaptive.average: batch   # swept (one value) so that the run directories say it: batch-s0
      seed: range(10)
