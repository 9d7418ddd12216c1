# @package _global_
# Figure 6, Fetch lifting a box with five skills, DIAYN alone: the paper's skills move the arm
# in different directions and never interact with the box. Same budget and seeds as Figure 5
# (fig5_empowerment_diayn), so the two compare job for job.
#   python train.py -m experiment=fig6_diayn hydra.sweep.dir=$HOME/runs/fig6
#   python -m empower_rl.analysis.staged fig6_diayn --root $HOME/runs/skills \
#       --stages 500000,1000000,2000000 --seeds 0 -- logger=csv progress=false   # CPU-sized
defaults:
  - override /env: fetch_box
  - override /reward: diayn
collector:
  total_frames: 2000000
logger:
  group: fig6_diayn
hydra:
  sweep:
    dir: multirun/fig6_diayn/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      reward: diayn
      seed: range(3)
