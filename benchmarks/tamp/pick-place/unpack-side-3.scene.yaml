# Unpack, 3 boxes, with a box to take out from under a shelf: the tray and long shelf of
# Unpack-5 (lower level top z = 0.10, upper level bottom z = 0.41); the gray box stands on the
# lower level, where no grasp from above fits, so it can leave only by a grasp from a side.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  tray: {center: [0.45, -0.25, 0.025], size: [0.3, 0.3, 0.01]}
  shelf-low: {center: [0.25, 0.45, 0.09], size: [0.7, 0.18, 0.02]}
  shelf-up: {center: [0.25, 0.45, 0.42], size: [0.7, 0.18, 0.02]}
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.08], color: green}
  gray: {size: [0.05, 0.05, 0.1], color: gray}
poses:
  tray-1: {surface: tray, x: 0.4, y: -0.2}
  tray-2: {surface: tray, x: 0.48, y: -0.28}
  tray-3: {surface: tray, x: 0.38, y: -0.32}
  shelf-1: {surface: shelf-low, x: 0.12, y: 0.45}
  shelf-2: {surface: shelf-low, x: 0.26, y: 0.45}
  shelf-3: {surface: shelf-low, x: 0.4, y: 0.45}
