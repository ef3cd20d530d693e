# The goal changes while the arm moves: the planner system re-plans once, from the arm's state
# at t = 1.5 s, to a second side grasp. Run:
#   nicol-drake simulate --scenario systems/replan.yaml --plot replan.png
scene:
  cuboids:
    - {name: wall, size: [0.2, 0.06, 0.3], translation: [0.6, -0.3, 0.95]}
start: [1.57, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
goals:
  # a side grasp at (0.6, -0.1, 0.95) m, behind the wall
  - {time: 0.0, q: [1.197, 0.544, 0.214, -0.109, -0.158, -0.107, -0.286, -0.626]}
  # changed mind: a side grasp at (0.5, -0.6, 1.0) m, on the near side of the wall
  - {time: 1.5, q: [1.226, -0.258, 0.041, 0.015, 0.109, 0.023, -0.335, 0.113]}
planner: {name: rrtconnect, numeric: {time_budget: 2.0, seed: 0}}
collision: {padding: 0.01}
controller: {kp: 400.0, kd: 40.0}
duration: 6.0
