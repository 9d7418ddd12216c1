# @package _global_
# Seconds, not minutes: every piece of the pipeline once, on 4 envs. python train.py experiment=smoke
collector:
  num_envs: 4
  num_workers: 2
  frames_per_batch: 400
  total_frames: 2000
algorithm:
  epochs: 2
  minibatch_size: 200
checkpoint_every_frames: 1000
evaluation:
  every_frames: 1000
  episodes: 2
