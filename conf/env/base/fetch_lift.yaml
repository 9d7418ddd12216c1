# What the Fetch lifting tasks (fetch_box, fetch_cylinder, fetch_sphere) share; each env file
# lists this first and says only its name, task and what else differs. (A folder of its own,
# so that it is no env= choice.)
# The paper's best bound on Fetch is JSD: the default here; bound=... on the command line wins.
defaults:
  - override /bound@_global_.bound: jsd   # needs bound before env in conf/config.yaml's defaults

name: ???                 # the env file's name
task: ???                 # its registered task (envs/registry.py)
num_envs: 60              # the paper's parallel Fetch envs
max_episode_steps: null   # null: the task's own episode length (its class's MAX_EPISODE_STEPS)
kwargs:                   # constructor keywords of the task (reward_scale, height_threshold, ...)
  object_rotation: matrix # object_state's rotation: matrix (two columns, 15-D, continuous) or euler
                          # (XYZ angles, 12-D, the paper's reading: jumps of 2 pi at +-pi; envs/common.py)
  impratio: 10.0          # MuJoCo's friction-cone impedance ratio: 10 stills the standing cylinder; a held
                          # box creeps 3.5x as much in the fingers as at gymnasium-robotics' 1 (envs/fetch_lift.py)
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
