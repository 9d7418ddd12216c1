# DIAYN (Eysenbach et al. 2018), the paper's skills section: a discriminator q(z | s') over the
# observation; r = log q(z | s') + log K. The run adds the skill primer (a one-hot `skill` drawn
# at each reset, kept for the episode) and `skill` to env.policy_keys (empower_rl/rewards/diayn.py).
defaults:
  - none
  - _self_
components:
  diayn:
    _target_: empower_rl.rewards.diayn.DIAYNReward
    _partial_: true
    skills: 5             # K, the paper's five skills
    input_keys: [observation]   # what the discriminator sees (the paper's DIAYN: the full state)
    hidden: [256, 256]
    lr: 3.0e-4
    epochs: 1             # passes over each batch (replay learners: each sample)
    minibatch_size: 1000
