# @package _global_
# debug=tiny with algorithm=ppo: one pass of two minibatches over each 100-frame batch.
defaults:
  - /debug/budget/tiny
  - _self_
algorithm:
  epochs: 1
  minibatch_size: 50
