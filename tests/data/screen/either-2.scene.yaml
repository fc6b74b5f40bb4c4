# A goal with two ways: green at "far" (out of reach, 0.95 m in front of the robot) or on the
# plate; only the plate is reachable.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  plate: {center: [0.4, 0.3, 0.11], size: [0.2, 0.2, 0.02]}
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.08], color: green}
poses:
  far: {surface: table, x: 0.95, y: 0.0}
  near: {surface: table, x: 0.4, y: -0.2}
  on-plate: {surface: plate, x: 0.4, y: 0.3}
  spare-1: {surface: table, x: 0.3, y: 0.05}
