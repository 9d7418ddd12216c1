# The paper's method as it reads (its literal reading; reward=empowerment_icm is the variant measured
# best here, docs/results/screen_box.md): empowerment and ICM, normalized, mixed by the adaptive weights
# w_icm = 0.5 (1 - tanh(slope (mean_envs r_icm - threshold))), w_emp = 1 - w_icm; r = r^e + 0.01 r^i.
defaults:
  - icm
  - empowerment
  - _self_
adaptive:
  icm: icm
  empowerment: empowerment
  threshold: 0.12
  slope: 200.0
  average: step           # r_icm averaged over the envs at each time step (the paper); batch: over
                          # the whole batch, a phase switch (docs/results/diagnosis.md section 5)
  calibrate: null         # N: threshold = factor x the mean raw ICM of collected batches N/2+1..N,
  factor: 4.0             # ICM alone until then (not the paper's; null: the constant threshold)
