# Unpack, 10 boxes: two trays (top z = 0.03) in front of the robot, one to its right and one to
# its left, each with a row of five boxes 0.11 m apart, at x = 0.22-0.66 m and
# |y| = 0.24 m; the boxes go onto the lower levels (top z = 0.10) of two long shelves at
# |y| = 0.48 m, each row to the shelf on its side, under upper levels (bottom z = 0.41) where
# top grasps do not fit. A box comes off its tray with a side grasp from the robot's side of the
# row; which shelf slots that grasp reaches depends on what still stands on the tray and the
# shelf, so the order matters.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  tray-left: {center: [0.44, 0.24, 0.025], size: [0.54, 0.12, 0.01]}
  tray-right: {center: [0.44, -0.24, 0.025], size: [0.54, 0.12, 0.01]}
  left-low: {center: [0.25, 0.48, 0.09], size: [0.7, 0.18, 0.02]}
  left-up: {center: [0.25, 0.48, 0.42], size: [0.7, 0.18, 0.02]}
  right-low: {center: [0.25, -0.48, 0.09], size: [0.7, 0.18, 0.02]}
  right-up: {center: [0.25, -0.48, 0.42], size: [0.7, 0.18, 0.02]}
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.08], color: green}
  blue: {size: [0.04, 0.04, 0.09], color: blue}
  magenta: {size: [0.05, 0.05, 0.12], color: magenta}
  orange: {size: [0.055, 0.055, 0.07], color: orange}
  cyan: {size: [0.045, 0.045, 0.1], color: cyan}
  yellow: {size: [0.05, 0.05, 0.09], color: yellow}
  purple: {size: [0.04, 0.04, 0.11], color: purple}
  brown: {size: [0.05, 0.05, 0.08], color: brown}
  gray: {size: [0.045, 0.045, 0.12], color: gray}
poses:
  tray-1: {surface: tray-right, x: 0.22, y: -0.24}
  tray-2: {surface: tray-right, x: 0.33, y: -0.24}
  tray-3: {surface: tray-right, x: 0.44, y: -0.24}
  tray-4: {surface: tray-right, x: 0.55, y: -0.24}
  tray-5: {surface: tray-right, x: 0.66, y: -0.24}
  tray-6: {surface: tray-left, x: 0.22, y: 0.24}
  tray-7: {surface: tray-left, x: 0.33, y: 0.24}
  tray-8: {surface: tray-left, x: 0.44, y: 0.24}
  tray-9: {surface: tray-left, x: 0.55, y: 0.24}
  tray-10: {surface: tray-left, x: 0.66, y: 0.24}
  left-1: {surface: left-low, x: 0.0, y: 0.48}
  left-2: {surface: left-low, x: 0.12, y: 0.48}
  left-3: {surface: left-low, x: 0.24, y: 0.48}
  left-4: {surface: left-low, x: 0.36, y: 0.48}
  left-5: {surface: left-low, x: 0.48, y: 0.48}
  right-1: {surface: right-low, x: 0.0, y: -0.48}
  right-2: {surface: right-low, x: 0.12, y: -0.48}
  right-3: {surface: right-low, x: 0.24, y: -0.48}
  right-4: {surface: right-low, x: 0.36, y: -0.48}
  right-5: {surface: right-low, x: 0.48, y: -0.48}
