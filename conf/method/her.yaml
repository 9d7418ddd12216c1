# @package _global_
# DDPG+HER as the paper ran it for Figure 3(e), "with 2 MPI processes with 30 parallel
# environments each ... other parameters set to default" (OpenAI baselines). Per baselines
# cycle each MPI worker collects one 50-step episode in each of its 30 envs, then takes 40
# optimizer steps of 256 samples with gradients averaged over the 2 workers: here one batch
# of 60 x 50 = 3,000 frames, then 40 steps of 512. That is 40 / 3,000 optimizer steps per
# frame, against 0.4 in algorithm=ddpg_her's default (baselines with one worker, 2 envs):
# far cheaper per frame, and slower to learn per frame (docs/offpolicy.md).
defaults:
  - override /algorithm: ddpg_her
  - override /reward: none
collector:
  num_envs: 60              # 2 MPI processes x 30 envs
  num_workers: 2
  frames_per_batch: 3000    # one episode per env: one baselines cycle
algorithm:
  batch_size: 512           # 2 workers x 256, gradients averaged
  updates_per_frame: 0.013333333333333334   # 40 steps per 3,000-frame cycle
