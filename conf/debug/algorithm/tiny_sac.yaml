# @package _global_
# debug=tiny with algorithm=sac: updates start after the first batch, on samples of 32.
defaults:
  - /debug/budget/tiny
  - _self_
algorithm:
  batch_size: 32
  warmup_frames: 100
