# Unpack, 3 boxes, loose spacing and other shelf heights: three boxes stand 0.15 m apart on a
# tray (top z = 0.03) in front of the robot, to its right; they go onto the lower level of a
# shelf on its left whose top is at z = 0.20, under an upper level with its bottom at z = 0.45.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  tray: {center: [0.45, -0.25, 0.025], size: [0.36, 0.36, 0.01]}
  shelf-low: {center: [0.3, 0.45, 0.19], size: [0.5, 0.18, 0.02]}
  shelf-up: {center: [0.3, 0.45, 0.46], size: [0.5, 0.18, 0.02]}
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.08], color: green}
  blue: {size: [0.04, 0.04, 0.09], color: blue}
poses:
  tray-1: {surface: tray, x: 0.35, y: -0.17}
  tray-2: {surface: tray, x: 0.5, y: -0.17}
  tray-3: {surface: tray, x: 0.42, y: -0.32}
  shelf-1: {surface: shelf-low, x: 0.15, y: 0.45}
  shelf-2: {surface: shelf-low, x: 0.3, y: 0.45}
  shelf-3: {surface: shelf-low, x: 0.45, y: 0.45}
