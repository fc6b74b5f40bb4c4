# Unpack, 5 boxes: boxes stand close together on a tray (top z = 0.03) in front of the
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
  blue:
    size: [0.04, 0.04, 0.09]
    color: [0.1, 0.2, 0.85]
  magenta:
    size: [0.05, 0.05, 0.12]
    color: [0.8, 0.1, 0.8]
  orange:
    size: [0.055, 0.055, 0.07]
    color: [0.95, 0.55, 0.1]
poses:
  tray-1: {surface: tray, x: 0.38, y: -0.18}
  tray-2: {surface: tray, x: 0.46, y: -0.18}
  tray-3: {surface: tray, x: 0.42, y: -0.26}
  tray-4: {surface: tray, x: 0.5, y: -0.3}
  tray-5: {surface: tray, x: 0.38, y: -0.32}
  shelf-1: {surface: shelf-low, x: 0.0, y: 0.45}
  shelf-2: {surface: shelf-low, x: 0.12, y: 0.45}
  shelf-3: {surface: shelf-low, x: 0.24, y: 0.45}
  shelf-4: {surface: shelf-low, x: 0.36, y: 0.45}
  shelf-5: {surface: shelf-low, x: 0.48, y: 0.45}
