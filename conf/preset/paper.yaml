# @package _global_
# The paper's Empowerment+ICM as its appendix writes it: the adaptive switch on the raw ICM
# averaged over the envs at each time step, threshold 0.12, on the jump-free object_state
# (rotation matrix columns; preset=paper_euler keeps the Euler angles as well).
defaults:
  - override /reward: empowerment_icm_paper
reward:
  adaptive:
    average: step
    threshold: 0.12
    calibrate: null
