# Unpack, 10 boxes: boxes stand on a tray (top z = 0.03) in front of the robot, in rows of 3, 4
# and 3, 0.12 m apart (looser than Unpack-5's tray, so that the set stays solvable without a
# predictor within two minutes); they go onto the lower levels (top z = 0.10) of two long
# shelves, one on the robot's left and one on its right, under the upper levels (bottom
# z = 0.41), where top grasps do not fit.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  tray:
    center: [0.5, 0.0, 0.025]
    size: [0.36, 0.48, 0.01]
  left-low:
    center: [0.25, 0.45, 0.09]
    size: [0.7, 0.18, 0.02]
  left-up:
    center: [0.25, 0.45, 0.42]
    size: [0.7, 0.18, 0.02]
  right-low:
    center: [0.25, -0.45, 0.09]
    size: [0.7, 0.18, 0.02]
  right-up:
    center: [0.25, -0.45, 0.42]
    size: [0.7, 0.18, 0.02]
boxes:
  red:
    size: [0.05, 0.05, 0.12]
    color: red
  green:
    size: [0.045, 0.045, 0.08]
    color: green
  blue:
    size: [0.04, 0.04, 0.09]
    color: blue
  magenta:
    size: [0.05, 0.05, 0.12]
    color: magenta
  orange:
    size: [0.055, 0.055, 0.07]
    color: orange
  cyan:
    size: [0.045, 0.045, 0.1]
    color: cyan
  yellow:
    size: [0.05, 0.05, 0.09]
    color: yellow
  purple:
    size: [0.04, 0.04, 0.11]
    color: purple
  brown:
    size: [0.05, 0.05, 0.08]
    color: brown
  gray:
    size: [0.045, 0.045, 0.12]
    color: gray
poses:
  tray-1: {surface: tray, x: 0.39, y: -0.12}
  tray-2: {surface: tray, x: 0.39, y: 0.0}
  tray-3: {surface: tray, x: 0.39, y: 0.12}
  tray-4: {surface: tray, x: 0.5, y: -0.18}
  tray-5: {surface: tray, x: 0.5, y: -0.06}
  tray-6: {surface: tray, x: 0.5, y: 0.06}
  tray-7: {surface: tray, x: 0.5, y: 0.18}
  tray-8: {surface: tray, x: 0.61, y: -0.12}
  tray-9: {surface: tray, x: 0.61, y: 0.0}
  tray-10: {surface: tray, x: 0.61, y: 0.12}
  left-1: {surface: left-low, x: 0.0, y: 0.45}
  left-2: {surface: left-low, x: 0.12, y: 0.45}
  left-3: {surface: left-low, x: 0.24, y: 0.45}
  left-4: {surface: left-low, x: 0.36, y: 0.45}
  left-5: {surface: left-low, x: 0.48, y: 0.45}
  right-1: {surface: right-low, x: 0.0, y: -0.45}
  right-2: {surface: right-low, x: 0.12, y: -0.45}
  right-3: {surface: right-low, x: 0.24, y: -0.45}
  right-4: {surface: right-low, x: 0.36, y: -0.45}
  right-5: {surface: right-low, x: 0.48, y: -0.45}
