# @package _global_
# preset=cal_batch with the empowerment critic trained harder: 4 epochs over each batch, 4
# policy negatives per transition, the paper's Adam lr 2e-4.
defaults:
  - cal_batch
reward:
  components:
    empowerment:
      epochs: 4
      negatives: 4
      lr: 2.0e-4
