# ICM forward-model curiosity on object_state; r = r^e + 0.01 * normalized r^icm.
defaults:
  - none
  - _self_
components:
  icm:
    _target_: empower_rl.rewards.icm.ICMReward
    _partial_: true
    hidden: [256]
    lr: 1.0e-3
    epochs: 1             # passes over each batch (replay learners: each sample)
    minibatch_size: 1000
    zero_init: true       # the untrained model predicts no motion; false: PyTorch default init (docs/results/diagnosis.md)
