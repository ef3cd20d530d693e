# NICOL reaches around a wall it only sees: its head camera renders the scene, Drake's
# DepthImageToPointCloud makes the cloud, and the planner plans against the cloud's obstacles
# (the space behind what the camera saw, and behind NICOL's own body, counts as obstacle);
# TOPPRA times the plan and an inverse-dynamics controller tracks it. Run:
#   nicol-drake simulate --scenario systems/camera.yaml --meshcat-html camera.html
scene:
  cuboids:
    - {name: wall, size: [0.2, 0.06, 0.3], translation: [0.6, -0.3, 0.95], rpy: [0.0, 0.0, 0.0]}
# a side grasp at (0.53, -0.77, 1.09) m, on the other side of the wall: the straight line to the
# goal runs through it. The arm starts at robot.LOOK, swung back out of the camera's view, so the
# camera sees the table whole (over the table, the arm would hide the way down, and what it hides
# counts as unseen space).
start: [1.5, -0.6, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
goal: [1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626]
planner:
  name: rrtconnect
  numeric: {time_budget: 2.0, seed: 0}
# the planner keeps no padding: the perceived balls already cover each voxel they were seen in
collision: {padding: 0.0}
perception:
  cameras: [{name: head}]
  settings: {unknown: occupied, voxel: 0.01}
controller: {kp: 400.0, kd: 40.0, ki: 0.0, feedforward_acceleration: true}
timing:
  velocity_limits: [1.0, 1.0, 1.0, 1.0, 1.2, 1.2, 1.5, 1.5]
  acceleration_limits: [2.0, 2.0, 2.0, 2.0, 2.5, 2.5, 3.0, 3.0]
  knot_step: 0.05
  max_deviation: 0.02
  deviation_step: 0.01
  max_tries: 4
duration: 10.0
time_step: 0.001
planner_period: 0.01
sample_period: 0.01
goal_tolerance: 0.01
