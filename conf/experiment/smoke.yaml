# @package _global_
# Seconds, not minutes: every piece of the pipeline once, with any algorithm (debug=tiny).
#   python train.py experiment=smoke
#   python train.py experiment=smoke algorithm=sac reward=icm env=fetch_sphere
#   python train.py experiment=smoke algorithm=ddpg_her reward=none env=fetch_pick_place
defaults:
  - override /debug: tiny
