# @package _global_
# preset=cal_batch with forgetting normalization: each reward's running moments pool at most
# 30,000 values (10 Fetch batches), not all history.
defaults:
  - cal_batch
reward:
  norm_window: 30000
