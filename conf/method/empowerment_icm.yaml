# @package _global_
# The paper's method: PPO with the adaptive Empowerment+ICM intrinsic reward (Figure 3(e)'s
# other curve; what reward=empowerment_icm with the default algorithm=ppo runs).
defaults:
  - override /algorithm: ppo
  - override /reward: empowerment_icm
