# Reorder, 10 boxes: two cupboards of two floating shelves (tops at z = 0.10 and 0.36) in
# front of the robot, on its left (y > 0) and on its right (y < 0), open towards it; each shelf
# holds a row of five poses 0.12 m apart (wide enough for a side grasp between neighbours).
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  a-low:
    center: [0.45, 0.34, 0.09]
    size: [0.18, 0.6, 0.02]
  a-up:
    center: [0.45, 0.34, 0.35]
    size: [0.18, 0.6, 0.02]
  b-low:
    center: [0.45, -0.34, 0.09]
    size: [0.18, 0.6, 0.02]
  b-up:
    center: [0.45, -0.34, 0.35]
    size: [0.18, 0.6, 0.02]
boxes:
  red:
    size: [0.05, 0.05, 0.12]
    color: red
  green:
    size: [0.045, 0.045, 0.1]
    color: green
  blue:
    size: [0.05, 0.05, 0.14]
    color: blue
  magenta:
    size: [0.05, 0.05, 0.1]
    color: magenta
  orange:
    size: [0.055, 0.055, 0.08]
    color: orange
  cyan:
    size: [0.045, 0.045, 0.12]
    color: cyan
  yellow:
    size: [0.05, 0.05, 0.09]
    color: yellow
  purple:
    size: [0.04, 0.04, 0.11]
    color: purple
  brown:
    size: [0.05, 0.05, 0.13]
    color: brown
  gray:
    size: [0.045, 0.045, 0.08]
    color: gray
poses:
  a-low-1: {surface: a-low, x: 0.45, y: 0.1}
  a-low-2: {surface: a-low, x: 0.45, y: 0.22}
  a-low-3: {surface: a-low, x: 0.45, y: 0.34}
  a-low-4: {surface: a-low, x: 0.45, y: 0.46}
  a-low-5: {surface: a-low, x: 0.45, y: 0.58}
  a-up-1: {surface: a-up, x: 0.45, y: 0.1}
  a-up-2: {surface: a-up, x: 0.45, y: 0.22}
  a-up-3: {surface: a-up, x: 0.45, y: 0.34}
  a-up-4: {surface: a-up, x: 0.45, y: 0.46}
  a-up-5: {surface: a-up, x: 0.45, y: 0.58}
  b-low-1: {surface: b-low, x: 0.45, y: -0.58}
  b-low-2: {surface: b-low, x: 0.45, y: -0.46}
  b-low-3: {surface: b-low, x: 0.45, y: -0.34}
  b-low-4: {surface: b-low, x: 0.45, y: -0.22}
  b-low-5: {surface: b-low, x: 0.45, y: -0.1}
  b-up-1: {surface: b-up, x: 0.45, y: -0.58}
  b-up-2: {surface: b-up, x: 0.45, y: -0.46}
  b-up-3: {surface: b-up, x: 0.45, y: -0.34}
  b-up-4: {surface: b-up, x: 0.45, y: -0.22}
  b-up-5: {surface: b-up, x: 0.45, y: -0.1}
