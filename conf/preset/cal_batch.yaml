# @package _global_
# The batch-averaged switch with the self-calibrated threshold (preset=cal's).
defaults:
  - cal
reward:
  adaptive:
    average: batch
