# @package _global_
# preset=cal_batch with the critic from PyTorch's init (bound.zero_init=false): the calibration
# batches pay no empowerment (w_icm = 1 until the threshold is set), so they are the critic's
# warm-up instead of a zeroed output layer. Declared for the screen's second round (screen_box.md).
defaults:
  - cal_batch
bound:
  zero_init: false
