# PR2 lifting a 0.06 m cube (Figure 2d, MuJoCo counterpart of the paper's Gazebo task);
# reward 500 (h - 0.012) while both fingers touch the box and it is >= 0.012 m up.
# The paper's best bound on PR2 is VLB: the default here; bound=... on the command line wins.
defaults:
  - override /bound@_global_.bound: vlb   # needs bound before env in conf/config.yaml's defaults

name: pr2_box
task: EmpowerRL/PR2Box-v0
num_envs: 40              # the paper's parallel PR2 envs ("due to its higher CPU requirement")
max_episode_steps: null   # null: the task's own episode length (its class's MAX_EPISODE_STEPS)
kwargs:                   # constructor keywords of the task (reward_scale, joint_step, ...)
  object_rotation: matrix # object_state's rotation: matrix (two columns, 15-D, continuous) or euler
                          # (XYZ angles, 12-D, the paper's reading: jumps of 2 pi at +-pi; envs/common.py)
policy_keys: [observation]   # what the policy and critic read
info_keys: [is_success, object_height, grasp, contact]
success_key: is_success
backend: batched          # what steps the task: batched (N MjData of one MjModel, empower_rl/batched.py;
                          # 1.3-1.6x the training frames/s, docs/benchmarks.md) or gymnasium (the
                          # registered classes in a SyncVectorEnv); the same numbers to the last bit
threads: 1                # physics threads per batched env (each collector worker has its own; 1 with
                          # 2 workers measured fastest on 2 cores)
transforms: []            # TorchRL transforms appended to each env after the standard chain, each a
                          # _target_ node (the home of a skill or observation transform)
