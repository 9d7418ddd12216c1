# @package _global_
# Figure 3(c), Fetch lifting a sphere: Empowerment+ICM's advantage is largest on round
# objects, which roll away when novelty is the only drive; Disagreement does much worse than
# ICM here; PPO alone stays near zero. 10 seeds.
#   python train.py -m experiment=fig3c_sphere hydra.sweep.dir=$HOME/runs/fig3c_sphere     # 4 rewards x 10 seeds
#   python train.py -m experiment=fig3c_sphere hydra.sweep.dir=$HOME/runs/fig3c_sphere collector.total_frames=2000000 seed=0,1,2   # CPU-sized
#   python -m empower_rl.analysis.plot $HOME/runs/fig3c_sphere --metric train/episode_return --out fig3c_sphere.png --table fig3c_sphere.md
# collector.total_frames is the one budget knob: frames per job. The paper gives no run
# length; 5M is our choice. Env counts are the env's (60 Fetch envs), the paper's.
defaults:
  - override /env: fetch_sphere
collector:
  total_frames: 5000000
logger:
  group: fig3c_sphere   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/fig3c_sphere/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      reward: none,icm,disagreement,empowerment_icm
      seed: range(10)
