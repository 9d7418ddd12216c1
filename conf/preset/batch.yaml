# @package _global_
# The paper's Empowerment+ICM with the switch on the ICM averaged over the whole batch (a phase
# switch; docs/results/diagnosis.md section 6), threshold 0.12.
defaults:
  - paper
reward:
  adaptive:
    average: batch
