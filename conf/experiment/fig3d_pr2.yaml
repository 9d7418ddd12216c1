# @package _global_
# Figure 3(d), PR2 lifting a box (38-D state, 8-D action, reward scale 500; VLB bound, the
# env's default): Empowerment+ICM does best, with wider CIs over only 8 seeds. The paper
# shows no PPO-alone curve here.
#   python train.py -m experiment=fig3d_pr2 hydra.sweep.dir=$HOME/runs/fig3d_pr2     # 3 rewards x 8 seeds
#   python train.py -m experiment=fig3d_pr2 hydra.sweep.dir=$HOME/runs/fig3d_pr2 collector.total_frames=2000000 seed=0,1,2   # CPU-sized
#   python -m empower_rl.analysis.plot $HOME/runs/fig3d_pr2 --metric train/episode_return --out fig3d_pr2.png --table fig3d_pr2.md
# collector.total_frames is the one budget knob: frames per job. The paper gives no run
# length; 5M is our choice. Env counts are the env's (40 PR2 envs), the paper's.
defaults:
  - override /env: pr2_box
collector:
  total_frames: 5000000
logger:
  group: fig3d_pr2   # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/fig3d_pr2/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      reward: icm,disagreement,empowerment_icm
      seed: range(8)
