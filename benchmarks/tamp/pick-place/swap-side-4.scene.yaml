# Swap, 4 boxes, with a box under a low plate: the plate on the robot's right has its bottom
# at z = 0.16, so the box under it (0.10 m tall) leaves only by a grasp from a side; two boxes
# on the table swap too; two spare poses on the table.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  plate: {center: [0.45, -0.25, 0.17], size: [0.2, 0.2, 0.02]}
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.1], color: green}
  blue: {size: [0.04, 0.04, 0.09], color: blue}
  orange: {size: [0.055, 0.055, 0.07], color: orange}
poses:
  on-plate: {surface: plate, x: 0.45, y: -0.25}
  under-plate: {surface: table, x: 0.45, y: -0.25}
  table-1: {surface: table, x: 0.35, y: 0.25}
  table-2: {surface: table, x: 0.55, y: 0.1}
  spare-1: {surface: table, x: 0.3, y: 0.0}
  spare-2: {surface: table, x: 0.6, y: 0.3}
