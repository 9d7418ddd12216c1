# Disagreement of five ICM-shaped forward models; r = r^e + 0.01 * normalized variance.
defaults:
  - none
  - _self_
components:
  disagreement:
    _target_: empower_rl.rewards.disagreement.DisagreementReward
    _partial_: true
    members: 5
    hidden: [256]
    lr: 1.0e-3
    epochs: 1             # passes over each batch (replay learners: each sample)
    minibatch_size: 1000
