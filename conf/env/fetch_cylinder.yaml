# Fetch lifting a standing cylinder, r 0.03 m, 0.1 m high (Figure 2b); reward 500 (h - 0.01) while the gripper centre is within 0.01 m of its centre.
# The paper's best bound on Fetch is JSD: the default here; bound=... on the command line wins.
defaults:
  - override /bound@_global_.bound: jsd   # needs bound before env in conf/config.yaml's defaults

name: fetch_cylinder
task: EmpowerRL/FetchCylinder-v0
num_envs: 60              # the paper's parallel Fetch envs
max_episode_steps: 50
kwargs: {}                # constructor keywords of the task (reward_scale, height_threshold, ...)
policy_keys: [observation]   # what the policy and critic read
info_keys: [is_success, object_height, grasp, contact, tilt]   # tilt: knocked over or not
success_key: is_success
goal_conditioned: false
