# @package _global_
# preset=cal_batch with each reward centred (running mean subtracted) before its std divides it.
defaults:
  - cal_batch
reward:
  norm_center: true
