# Swap, 3 boxes, other plate heights: a low plate (top z = 0.05) on the robot's left and a high
# plate (top z = 0.45) in front of it; the boxes on them and one on the table move in a cycle,
# with one spare pose on the table.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  plate-low: {center: [0.35, 0.3, 0.04], size: [0.2, 0.2, 0.02]}
  plate-high: {center: [0.55, 0.0, 0.44], size: [0.18, 0.18, 0.02]}
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.08], color: green}
  blue: {size: [0.04, 0.04, 0.09], color: blue}
poses:
  on-low: {surface: plate-low, x: 0.35, y: 0.3}
  on-high: {surface: plate-high, x: 0.55, y: 0.0}
  table-1: {surface: table, x: 0.35, y: -0.25}
  spare-1: {surface: table, x: 0.3, y: 0.05}
