# SAC (Haarnoja et al. 2018) with intrinsic rewards recomputed on every replay sample by the
# current reward networks (the paper's off-policy section, Figure 4).
#   python train.py algorithm=sac reward=empowerment_icm env=fetch_sphere
_target_: empower_rl.algorithms.sac.SAC
hidden: [256, 256]        # actor and each of the two Q networks, ReLU
lr: 3.0e-4                # actor, Q networks and temperature
gamma: 0.99
tau: 0.005                # target Q <- 0.995 target + 0.005 online, every step
alpha_init: 1.0
target_entropy: auto      # -dim(action)
batch_size: 256
buffer_size: 1000000      # transitions
updates_per_frame: 0.25   # optimizer steps per collected frame (update-to-data ratio)
warmup_frames: 10000      # frames stored before the first update
reward_update_every: 1    # train the intrinsic-reward networks on every k-th replay sample (reward_train: sample)
reward_train: sample      # when the reward networks train: sample = on replay samples (750 critic steps of 256
                          # per 3,000-frame batch: 88 % of SAC's time with reward=empowerment_icm, 18 frames/s
                          # on 2 cores, ~half with the paper's reward); batch = once on each collected batch,
                          # as PPO does (3 of 1,000), the samples only evaluated. Every sample's rewards are
                          # recomputed by the current networks either way (docs/offpolicy.md, docs/benchmarks.md)
draw_ahead: false         # with reward_train=batch: a batch's replay samples drawn before its steps and their
                          # rewards recomputed draw_chunk samples per call (one call's per sample, to float
                          # rounding; only the order of random draws changes). Measured end to end: 0.88x,
                          # no gain (docs/benchmarks.md)
draw_chunk: 8             # samples per reward call with draw_ahead (the fastest of 8, 32, 128 alone)
loss_impl: lean           # who computes SAC's losses: lean (the same losses of the same parameters and draws
                          # as SACLoss, in plain tensors, both Q networks in one batched matmul; equal to
                          # SACLoss to float rounding, tests/test_sac_lean.py; its steps 1.16x faster,
                          # docs/benchmarks.md) or torchrl (SACLoss itself, the reading before 2026-12-23)
