# @package _global_
# Not a figure of the paper: Figure 3(a)'s Empowerment+ICM with the adaptive switch averaged
# over the whole batch (a phase switch, as the paper's text describes it) instead of per time
# step over the parallel envs (the paper's formula). Measured in
# docs/results/diagnosis.md section 6: it lifts the box where the per-step switch does not.
# Everything else is fig3a_box's (env, PPO, budget, W&B group), so the two plot together:
#   python train.py -m experiment=fig3a_box_batch hydra.sweep.dir=$HOME/runs/fig3a_box_batch collector.total_frames=2000000 seed=0,1,2
#   python -m empower_rl.analysis.plot $HOME/runs/fig3a_box/*-s? $HOME/runs/fig3a_box_batch/*-s? \
#       --group-by reward --group-by reward.adaptive.average --metric eval/success_rate --out fig3a_batch.png
defaults:
  - fig3a_box
  - _self_
hydra:
  sweeper:
    params:   # merged into fig3a_box's: its seeds, one reward, one switch (run dirs empowerment_icm_paper-batch-s0 ...)
      reward: empowerment_icm_paper   # the paper's reading (as these runs were made), with the batch switch
      reward.adaptive.average: batch
