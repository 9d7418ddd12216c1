# @package _global_
# Disagreement alone (a baseline of the confirmation; the same as reward=disagreement).
defaults:
  - override /reward: disagreement
