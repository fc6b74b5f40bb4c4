# Unpack, 2 boxes: boxes stand close together on a tray (top z = 0.03) in front of the
# robot, to its right; they go onto the lower level of a long shelf on its left (top z = 0.10),
# under the upper level (bottom z = 0.41), where top grasps do not fit.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  tray:
    center: [0.45, -0.25, 0.025]
    size: [0.3, 0.3, 0.01]
  shelf-low:
    center: [0.25, 0.45, 0.09]
    size: [0.7, 0.18, 0.02]
  shelf-up:
    center: [0.25, 0.45, 0.42]
    size: [0.7, 0.18, 0.02]
boxes:
  red:
    size: [0.05, 0.05, 0.12]
    color: [0.85, 0.1, 0.1]
  green:
    size: [0.045, 0.045, 0.08]
    color: [0.1, 0.75, 0.1]
poses:
  tray-1: {surface: tray, x: 0.42, y: -0.22}
  tray-2: {surface: tray, x: 0.48, y: -0.28}
  shelf-1: {surface: shelf-low, x: 0.12, y: 0.45}
  shelf-2: {surface: shelf-low, x: 0.3, y: 0.45}
