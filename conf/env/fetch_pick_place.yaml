# Fetch pick-and-place (gymnasium-robotics FetchPickAndPlace-v4 with the paper's 0/1 reward).
# The paper's best bound on Fetch is JSD: the default here; bound=... on the command line wins.
defaults:
  - override /bound@_global_.bound: jsd   # needs bound before env in conf/config.yaml's defaults

name: fetch_pick_place
task: EmpowerRL/FetchPickAndPlace-v0
num_envs: 60              # the paper's parallel Fetch envs
max_episode_steps: null   # null: the task's own episode length (its class's MAX_EPISODE_STEPS)
kwargs:                   # constructor keywords of the task
  object_rotation: matrix # object_state's rotation: matrix (two columns, 15-D, continuous) or euler
                          # (XYZ angles, 12-D, the paper's reading: jumps of 2 pi at +-pi; envs/common.py)
policy_keys: [observation, desired_goal]   # what the policy and critic read
info_keys: [is_success, object_height, grasp]
success_key: is_success
backend: batched          # what steps the task: batched (N MjData of one MjModel, empower_rl/batched.py;
                          # 1.3-1.6x the training frames/s, docs/benchmarks.md) or gymnasium (the
                          # registered classes in a SyncVectorEnv); the same numbers to the last bit
threads: 1                # physics threads per batched env (each collector worker has its own; 1 with
                          # 2 workers measured fastest on 2 cores)
transforms: []            # TorchRL transforms appended to each env after the standard chain, each a
                          # _target_ node (the home of a skill or observation transform)
