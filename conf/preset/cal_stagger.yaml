# @package _global_
# preset=cal with the envs' episode clocks started apart, so the per-time-step ICM average is
# over envs at different points of their episodes (batched backend).
defaults:
  - cal
collector:
  stagger: true
