# @package _global_
# debug=tiny with algorithm=ddpg_her (env=fetch_pick_place): updates start after the first
# batch (one whole episode per env), on samples of 32.
defaults:
  - /debug/budget/tiny
  - _self_
algorithm:
  batch_size: 32
  warmup_frames: 100
