# @package hydra.launcher
# Ray (pip install ".[ray]"): each job of a sweep is one Ray task on an existing Ray cluster.
#   ray start --head --num-cpus=<cores>      # on this machine (or the cluster's head node)
#   python train.py -m experiment=fig3a_box hydra/launcher=ray hydra.sweep.dir=$HOME/runs/fig3a_box
#   ... hydra.launcher.ray.init.address=<head ip>:6379      # a cluster started elsewhere
# Every node needs this package installed (the same environment) and hydra.sweep.dir on a
# filesystem they share; a job that stops (a preempted node) continues with resume=auto when
# the same sweep command runs again. hydra.launcher.ray.init.address=null starts a throw-away
# Ray instance inside this command instead.
_target_: hydra_plugins.hydra_ray_launcher.ray_launcher.RayLauncher
ray:
  init:
    address: auto             # the cluster `ray start --head` started on this machine
    object_store_memory: null # Ray's own size (the plugin's 75 MB default is refused by an existing cluster)
  remote:
    num_cpus: 2               # a run needs about 2 cores: the trainer + its collector workers (conf/collector)
