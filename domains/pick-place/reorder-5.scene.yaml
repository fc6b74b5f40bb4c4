# Reorder, 5 boxes: two cupboards of two floating shelves (tops at z = 0.10 and 0.36),
# on the robot's left (y = +0.45) and right (y = -0.45). Units: metres, radians.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  a-low:
    center: [0.36, 0.45, 0.09]
    size: [0.36, 0.18, 0.02]
  a-up:
    center: [0.36, 0.45, 0.35]
    size: [0.36, 0.18, 0.02]
  b-low:
    center: [0.36, -0.45, 0.09]
    size: [0.36, 0.18, 0.02]
  b-up:
    center: [0.36, -0.45, 0.35]
    size: [0.36, 0.18, 0.02]
boxes:
  red:
    size: [0.05, 0.05, 0.12]
    color: [0.85, 0.1, 0.1]
  green:
    size: [0.045, 0.045, 0.1]
    color: [0.1, 0.75, 0.1]
  blue:
    size: [0.05, 0.05, 0.14]
    color: [0.1, 0.2, 0.85]
  magenta:
    size: [0.05, 0.05, 0.1]
    color: [0.8, 0.1, 0.8]
  orange:
    size: [0.055, 0.055, 0.07]
    color: [0.95, 0.55, 0.1]
poses:
  a-low-1: {surface: a-low, x: 0.24, y: 0.45}
  a-low-2: {surface: a-low, x: 0.36, y: 0.45}
  a-low-3: {surface: a-low, x: 0.48, y: 0.45}
  a-up-1: {surface: a-up, x: 0.24, y: 0.45}
  a-up-2: {surface: a-up, x: 0.36, y: 0.45}
  a-up-3: {surface: a-up, x: 0.48, y: 0.45}
  b-low-1: {surface: b-low, x: 0.24, y: -0.45}
  b-low-2: {surface: b-low, x: 0.36, y: -0.45}
  b-low-3: {surface: b-low, x: 0.48, y: -0.45}
  b-up-1: {surface: b-up, x: 0.24, y: -0.45}
  b-up-2: {surface: b-up, x: 0.36, y: -0.45}
  b-up-3: {surface: b-up, x: 0.48, y: -0.45}
