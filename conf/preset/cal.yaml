# @package _global_
# The paper's per-time-step switch with its threshold set from the run itself: 4 x the mean raw
# ICM of collected batches 11-20 (ICM alone until then), instead of the constant 0.12.
defaults:
  - paper
reward:
  adaptive:
    calibrate: 20
    factor: 4.0
