# @package _global_
# ICM alone (the screening's reference; the same as reward=icm).
defaults:
  - override /reward: icm
