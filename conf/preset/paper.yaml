# @package _global_
# The paper's Empowerment+ICM as its appendix writes it: the adaptive switch on the raw ICM
# averaged over the envs at each time step, threshold 0.12, on the jump-free object_state
# (rotation matrix columns; preset=paper_euler keeps the Euler angles as well). Those values are
# reward=empowerment_icm_paper's own: this preset selects it, whatever reward the experiment
# names, so the cal* presets built on it start from the paper's reading.
defaults:
  - override /reward: empowerment_icm_paper
