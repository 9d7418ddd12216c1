# Empowerment I(a_t; s^ex_{t+1} | s_t) from the bound chosen with bound=vlb|kld|jsd.
defaults:
  - none
  - _self_
components:
  empowerment:
    _target_: empower_rl.rewards.empowerment.EmpowermentReward
    _partial_: true
    bound: ${bound}
    negatives: 1          # policy samples per transition for the critic bounds
    state_keys: [observation]
    object_change: false  # true: the critic reads s^ex_{t+1} - s^ex_t (the same MI given s_t; not the paper's)
    lr: 3.0e-4
    epochs: 1             # passes over each batch (replay learners: each sample)
    minibatch_size: 1000
    replay_frames: 0      # N: minibatches drawn from the last N transitions, not the batch alone (not the paper's)
