# Empowerment+ICM as measured best here (issue 26; docs/results/screen_box.md): the paper's method
# (reward=empowerment_icm_paper, its literal reading) with three changes the paper leaves open or
# does not make, screened on the box (preset=cal_batch_critic: lift reward per step 0.283 over
# 450k-500k frames, mean of 3 seeds, against 0.095 for ICM, one of whose seeds lifts as well, and
# 0.047 for the paper's reading; the 2M x 5-seed confirmation beside ICM and Disagreement decides):
# - the switch reads ICM averaged over the whole batch, not per time step over the envs;
# - its threshold is the run's own: 4 x the mean raw ICM of collected batches 11-20 (ICM alone until
#   then), not the constant 0.12, which was set in other units (docs/results/screen_box.md);
# - the critic trains harder: 4 epochs over each batch, 4 policy negatives per transition, and
#   the paper's Adam lr 2e-4 (the paper's one epoch barely trains it; issue 26 item 5).
# Any of them back: reward.adaptive.average=step, reward.adaptive.calibrate=null,
# reward.components.empowerment.epochs=1 (...negatives=1, ...lr=3e-4); all of them: reward=empowerment_icm_paper.
defaults:
  - empowerment_icm_paper
  - _self_
adaptive:
  average: batch
  calibrate: 20
  factor: 4.0
components:
  empowerment:
    epochs: 4
    negatives: 4
    lr: 2.0e-4
