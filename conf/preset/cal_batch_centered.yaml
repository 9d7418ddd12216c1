# @package _global_
# preset=cal_batch with the centred critic start (bound.centered): T starts at "no information"
# as with a zeroed output layer, and learns as fast as from PyTorch's init (held-out MI
# benchmark, docs/mi_benchmark.md). Declared for the screen's second round (screen_box.md).
defaults:
  - cal_batch
bound:
  centered: true
