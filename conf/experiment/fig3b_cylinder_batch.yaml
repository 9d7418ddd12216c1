# @package _global_
# Not a figure of the paper: Figure 3(b)'s Empowerment+ICM with the adaptive switch averaged
# over the whole batch instead of per time step over the parallel envs (the paper's formula,
# the default), as fig3a_box_batch is for the box (docs/results/diagnosis.md section 6).
# Everything else is fig3b_cylinder's (env, PPO, budget, W&B group), so the two plot together:
#   python train.py -m experiment=fig3b_cylinder_batch hydra.sweep.dir=$HOME/runs/fig3b_cylinder_batch collector.total_frames=500000 seed=0,1,2
#   python -m empower_rl.analysis.plot $HOME/runs/fig3b_cylinder/*-s? $HOME/runs/fig3b_cylinder_batch/*-s? \
#       --group-by reward --group-by reward.adaptive.average --metric train/grasp_fraction --out fig3b_batch.png
defaults:
  - fig3b_cylinder
  - _self_
hydra:
  sweeper:
    params:   # merged into fig3b_cylinder's: its seeds, one reward, one switch (run dirs empowerment_icm_paper-batch-s0 ...)
      reward: empowerment_icm_paper   # the paper's reading (as these runs were made), with the batch switch
      reward.adaptive.average: batch
