# @package _global_
# Figure 3(a), Fetch lifting a box: Empowerment+ICM (the paper's method) reaches higher
# lifting reward faster than ICM and Disagreement (Disagreement catches up after a long
# time on the box), and PPO with no intrinsic reward stays near zero. 10 seeds.
#   python train.py -m experiment=fig3a_box hydra.sweep.dir=$HOME/runs/fig3a_box     # 4 rewards x 10 seeds
#   python train.py -m experiment=fig3a_box hydra.sweep.dir=$HOME/runs/fig3a_box collector.total_frames=2000000 seed=0,1,2   # CPU-sized
#   python -m empower_rl.analysis.plot $HOME/runs/fig3a_box --metric train/episode_return --out fig3a_box.png --table fig3a_box.md
# collector.total_frames is the one budget knob: frames per job. The paper gives no run
# length; 5M is our choice. Env counts are the env's (60 Fetch envs), the paper's.
defaults:
  - override /env: fetch_box
collector:
  total_frames: 5000000
logger:
  group: fig3a_box   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/fig3a_box/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      reward: none,icm,disagreement,empowerment_icm
      seed: range(10)
