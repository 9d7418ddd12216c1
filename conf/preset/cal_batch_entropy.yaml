# @package _global_
# preset=cal_batch with PPO's entropy bonus 10x (0.01), to keep the policy from collapsing.
defaults:
  - cal_batch
algorithm:
  entropy_coeff: 0.01
