# @package _global_
# PPO with the task reward alone (the same as reward=none).
defaults:
  - override /reward: none
