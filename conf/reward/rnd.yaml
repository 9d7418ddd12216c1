# Random network distillation on the next observation (an extra baseline; TorchRL's networks and loss).
defaults:
  - none
  - _self_
components:
  rnd:
    _target_: empower_rl.rewards.rnd.RNDReward
    _partial_: true
    key: observation
    hidden: [256, 256]
    features: 64
    lr: 1.0e-4
    epochs: 1             # passes over each batch (replay learners: each sample)
    minibatch_size: 1000
