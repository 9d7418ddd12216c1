# @package _global_
# Figure 4, Fetch lifting a sphere with Empowerment+ICM: the off-policy version (SAC, the
# intrinsic rewards recomputed by the current networks on every replay sample) is much more
# sample-efficient than the on-policy one (PPO). 10 seeds.
#   python train.py -m experiment=fig4_offpolicy hydra.sweep.dir=$HOME/runs/fig4_offpolicy   # 2 algorithms x 10 seeds
#   python train.py -m experiment=fig4_offpolicy hydra.sweep.dir=$HOME/runs/fig4_offpolicy collector.total_frames=2000000 seed=0,1,2
#   python -m empower_rl.analysis.plot $HOME/runs/fig4_offpolicy --metric train/episode_return --out fig4.png --table fig4.md
# Both run their conf/algorithm/ defaults (the paper gives no SAC settings): an algorithm
# key set here would be refused by the other algorithm. collector.total_frames is the one
# budget knob (frames per job); the paper gives no run length, 5M is our choice.
defaults:
  - override /reward: empowerment_icm_paper   # the paper's reading: reward=empowerment_icm was chosen on PPO
                                           # (its critic's 4 epochs are 4 passes over every replay sample here)
  - override /env: fetch_sphere
collector:
  total_frames: 5000000
logger:
  group: fig4_offpolicy     # the W&B group; analysis.plot refuses to mix figures
hydra:
  sweep:
    dir: multirun/fig4_offpolicy/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      algorithm: ppo,sac
      seed: range(10)
