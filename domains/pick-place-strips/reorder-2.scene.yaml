# Reorder, 2 boxes: two cupboards of two floating shelves (tops at z = 0.10 and 0.36)
# in front of the robot, on its left (y = +0.30) and on its right (y = -0.30), open
# towards it; each shelf holds a row of three poses. Units: metres, radians.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  a-low:
    center: [0.5, 0.3, 0.09]
    size: [0.18, 0.4, 0.02]
  a-up:
    center: [0.5, 0.3, 0.35]
    size: [0.18, 0.4, 0.02]
  b-low:
    center: [0.5, -0.3, 0.09]
    size: [0.18, 0.4, 0.02]
  b-up:
    center: [0.5, -0.3, 0.35]
    size: [0.18, 0.4, 0.02]
boxes:
  red:
    size: [0.05, 0.05, 0.12]
    color: [0.85, 0.1, 0.1]
  green:
    size: [0.045, 0.045, 0.1]
    color: [0.1, 0.75, 0.1]
poses:
  a-low-1: {surface: a-low, x: 0.5, y: 0.18}
  a-low-2: {surface: a-low, x: 0.5, y: 0.3}
  a-low-3: {surface: a-low, x: 0.5, y: 0.42}
  a-up-1: {surface: a-up, x: 0.5, y: 0.18}
  a-up-2: {surface: a-up, x: 0.5, y: 0.3}
  a-up-3: {surface: a-up, x: 0.5, y: 0.42}
  b-low-1: {surface: b-low, x: 0.5, y: -0.42}
  b-low-2: {surface: b-low, x: 0.5, y: -0.3}
  b-low-3: {surface: b-low, x: 0.5, y: -0.18}
  b-up-1: {surface: b-up, x: 0.5, y: -0.42}
  b-up-2: {surface: b-up, x: 0.5, y: -0.3}
  b-up-3: {surface: b-up, x: 0.5, y: -0.18}
