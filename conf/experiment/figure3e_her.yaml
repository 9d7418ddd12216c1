# @package _global_
# Figure 3(e)'s HER half alone: experiment=fig3e_pick_place with method=her (DDPG+HER as the
# paper ran it, conf/method/her.yaml), 10 seeds, in the same W&B group.
#   python train.py experiment=figure3e_her            # one run, seed 0
#   python train.py -m experiment=figure3e_her         # the 10 seeds
defaults:
  - fig3e_pick_place
  - override /method: her
hydra:
  sweeper:
    params:
      method: her
