# @package _global_
# Seconds: every piece of an off-policy run once, on 4 envs (experiment=smoke sets PPO's knobs).
#   python train.py experiment=smoke_offpolicy algorithm=sac reward=icm env=fetch_sphere
#   python train.py experiment=smoke_offpolicy algorithm=ddpg_her reward=none env=fetch_pick_place
collector:
  num_envs: 4
  num_workers: 2
  frames_per_batch: 400     # 100 steps per env: whole 50-step episodes, as HER needs
  total_frames: 2000
algorithm:
  batch_size: 64
  warmup_frames: 400
checkpoint_every_frames: 1000
evaluation:
  every_frames: 1000
  episodes: 2
