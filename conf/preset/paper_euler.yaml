# @package _global_
# The paper's literal reading, as this project ran it up to 2026-12-18 (docs/results/fig3a_box.md):
# preset=paper with object_state's rotation as XYZ Euler angles, which jump by 2 pi at +-pi.
defaults:
  - paper
env:
  kwargs:
    object_rotation: euler
