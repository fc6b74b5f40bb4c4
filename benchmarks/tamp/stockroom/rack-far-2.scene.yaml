# No feasible plan (out of reach): the rack of rack-3, and the jar on the counter 0.95 m in
# front of the robot, beyond the arm's reach; the tin is within reach.
table: {size: [2.0, 2.0, 0.05]}
surfaces:
  rack-low: {center: [0.55, 0.0, 0.09], size: [0.18, 0.44, 0.02], color: brown}
  rack-up: {center: [0.55, 0.0, 0.35], size: [0.18, 0.44, 0.02], color: brown}
boxes:
  jar: {size: [0.05, 0.05, 0.11], color: blue}
  tin: {size: [0.055, 0.055, 0.08], color: orange}
poses:
  low-1: {surface: rack-low, x: 0.55, y: 0.1}
  low-2: {surface: rack-low, x: 0.55, y: -0.1}
  up-1: {surface: rack-up, x: 0.55, y: 0.1}
  far-counter: {surface: table, x: 0.95, y: 0.0}
  counter-1: {surface: table, x: 0.35, y: 0.35}
