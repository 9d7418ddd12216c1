algorithm:
  _target_: empower_rl.algorithms.ppo.PPO
  hidden:
  - 128
  - 64
  - 32
  lr: 0.0002
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  epochs: 10
  minibatch_size: 1000
  entropy_coeff: 0.001
  critic_coeff: 0.5
  max_grad_norm: 1.0
  scale: state
  scale_init: 1.0
  policy_head_gain: null
  obs_norm: false
  overlap_reward_train: true
reward:
  _target_: empower_rl.rewards.make_reward
  components:
    icm:
      _target_: empower_rl.rewards.icm.ICMReward
      _partial_: true
      hidden:
      - 256
      lr: 0.001
      epochs: 1
      minibatch_size: 1000
      zero_init: true
  beta: 0.01
  normalize: true
  norm_center: false
  norm_window: null
  adaptive: null
bound:
  _target_: empower_rl.bounds.JSDBound
  _partial_: true
  hidden:
  - 512
  - 512
  - 216
  - 128
  - 64
  - 32
  glu_layers: 0
  glu_gates: 256
  activation: relu
  zero_init: true
  centered: false
env:
  name: fetch_cylinder
  task: EmpowerRL/FetchCylinder-v0
  num_envs: 60
  max_episode_steps: null
  kwargs:
    object_rotation: matrix
    impratio: 10.0
  policy_keys:
  - observation
  info_keys:
  - is_success
  - object_height
  - grasp
  - contact
  - tilt
  success_key: is_success
  backend: batched
  threads: 1
  transforms: []
logger:
  backends: []
  project: empower-rl
  group: confirm_cylinder
  tags: []
collector:
  num_envs: ${env.num_envs}
  num_workers: 2
  frames_per_batch: 3000
  total_frames: 1000000
  stagger: false
  exact_resume: true
seed: 2
device: cpu
resume: /root/runs/confirm_cylinder/icm-s2
checkpoint_every_frames: 100000
checkpoint_every_minutes: null
checkpoint_replay: true
evaluation:
  every_frames: 100000
  episodes: 10
  video: false
  sampled: true
progress: false
update_threads: null
