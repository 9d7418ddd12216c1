# @package _global_
# Figure 3(e), Fetch pick-and-place: HER's mean success rises much faster but stays near 0.5
# (none of its 10 runs reaches 0.6: it learns to push to the goals on the table), while
# Empowerment+ICM starts slower and 3 of its 10 runs learn to lift and reach the goals in the
# air, with success near 1. Dashed lines: each method's lowest and highest seed (--minmax).
#   python train.py -m experiment=fig3e_pick_place hydra.sweep.dir=$HOME/runs/fig3e_pick_place   # 2 methods x 10 seeds
#   python train.py -m experiment=fig3e_pick_place hydra.sweep.dir=$HOME/runs/fig3e_pick_place collector.total_frames=2000000 seed=0,1,2
#   python -m empower_rl.analysis.plot $HOME/runs/fig3e_pick_place --metric eval/success_rate --minmax --out fig3e.png --table fig3e.md
# The methods are conf/method/ files (an algorithm, a reward and their settings each):
# method=her is DDPG+HER as the paper ran it, method=empowerment_icm PPO with the paper's
# reward. experiment=figure3e_her is the HER half alone. collector.total_frames is the one
# budget knob (frames per job); the paper gives no run length, 5M is our choice.
defaults:
  - override /method: empowerment_icm
  - override /env: fetch_pick_place
collector:
  total_frames: 5000000
evaluation:
  every_frames: 30000       # 10 HER cycles
  episodes: 20
logger:
  group: fig3e_pick_place   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/fig3e_pick_place/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      method: empowerment_icm,her
      seed: range(10)
