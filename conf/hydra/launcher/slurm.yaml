# @package hydra.launcher
# Slurm through submitit (pip install -e ".[slurm]"), with requeue on timeout and preemption:
#   python train.py -m experiment=fig3a_box hydra/launcher=slurm hydra.launcher.partition=<p> \
#       hydra.sweep.dir=$HOME/runs/fig3a_box
# Slurm sends SIGUSR2 signal_delay_s before the time limit; the run writes a checkpoint at its
# next batch, submitit requeues the job, and the requeued job continues with resume=auto (the
# default) in the same run directory. A run needs about 2 cores (trainer + collector workers).
defaults:
  - submitit_slurm

timeout_min: 240          # per attempt; a long run takes several attempts
signal_delay_s: 120       # SIGUSR2 this long before the limit: enough for a batch and a checkpoint
max_num_timeout: 50       # requeues on timeout (preemptions do not count)
cpus_per_task: 2          # one collector worker per core, the trainer beside them (conf/collector)
tasks_per_node: 1
mem_gb: 8
array_parallelism: 64     # jobs of a sweep running at once
