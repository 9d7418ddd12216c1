# @package _global_
# debug=tiny's algorithm-neutral settings (conf/debug/tiny.yaml): 2 envs x 50 steps per batch,
# one Fetch episode each (whole episodes, as HER needs), 2 batches.
collector:
  num_envs: 2
  num_workers: 2
  frames_per_batch: 100
  total_frames: 200
checkpoint_every_frames: 100
evaluation:
  every_frames: 200
  episodes: 2
