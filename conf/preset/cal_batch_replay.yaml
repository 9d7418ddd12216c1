# @package _global_
# preset=cal_batch with the empowerment critic trained on minibatches drawn from its last
# 30,000 transitions (10 Fetch batches) instead of the current batch alone (same steps).
defaults:
  - cal_batch
reward:
  components:
    empowerment:
      replay_frames: 30000
