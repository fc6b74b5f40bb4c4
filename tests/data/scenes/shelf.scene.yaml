# A table, a shelf in front of the robot and a tray to its left; three boxes.
table: {size: [2.0, 2.0, 0.05]}
surfaces:
  shelf1: {center: [0.6, 0.0, 0.30], size: [0.3, 0.6, 0.02]}
  tray: {center: [0.1, 0.55, 0.15], size: [0.3, 0.3, 0.02], yaw: 0.3, color: gray}
boxes:
  b1: {size: [0.05, 0.05, 0.12], color: red}
  b2: {size: [0.06, 0.04, 0.10], color: blue}
  b3: {size: [0.05, 0.05, 0.08], color: [0.2, 0.7, 0.3]}
poses:
  p1: {surface: table, x: 0.6, y: 0.0}
  p2: {surface: shelf1, x: 0.6, y: 0.15, yaw: 0.5}
  p3: {surface: tray, x: 0.1, y: 0.55}
  p4: {surface: table, x: 0.4, y: -0.35}
placements:
  b1: p1
  b2: p2
  b3: p3
