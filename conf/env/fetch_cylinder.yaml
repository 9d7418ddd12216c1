# Fetch lifting a standing cylinder, r 0.03 m, 0.1 m high (Figure 2b); reward 500 (h - 0.01) while the gripper centre is within 0.01 m of its centre.
defaults:
  - base/fetch_lift@_here_
  - _self_

name: fetch_cylinder
task: EmpowerRL/FetchCylinder-v0
info_keys: [is_success, object_height, grasp, contact, tilt]   # tilt: knocked over or not
