# @package _global_
# Figure 3(b), Fetch lifting a standing cylinder (the hardest Fetch task, reward scale 500):
# Empowerment+ICM lifts more and sooner than ICM and Disagreement, and is the only one that
# learns to pick the cylinder from the top without knocking it over; PPO alone stays near
# zero. 10 seeds.
#   python train.py -m experiment=fig3b_cylinder hydra.sweep.dir=$HOME/runs/fig3b_cylinder     # 4 rewards x 10 seeds
#   python train.py -m experiment=fig3b_cylinder hydra.sweep.dir=$HOME/runs/fig3b_cylinder collector.total_frames=2000000 seed=0,1,2   # CPU-sized
#   python -m empower_rl.analysis.plot $HOME/runs/fig3b_cylinder --metric train/episode_return --out fig3b_cylinder.png --table fig3b_cylinder.md
# collector.total_frames is the one budget knob: frames per job. The paper gives no run
# length; 5M is our choice. Env counts are the env's (60 Fetch envs), the paper's.
defaults:
  - override /env: fetch_cylinder
collector:
  total_frames: 5000000
logger:
  group: fig3b_cylinder   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/fig3b_cylinder/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      reward: none,icm,disagreement,empowerment_icm
      seed: range(10)
