# Fetch lifting a sphere of radius 0.04 m (Figure 2c); reward 50 (h - 0.01) while the gripper centre is within 0.01 m of its centre.
defaults:
  - base/fetch_lift@_here_
  - _self_

name: fetch_sphere
task: EmpowerRL/FetchSphere-v0
