# No feasible plan (too wide): the crate-like orange box is 0.09 m wide on every side, more than
# the gripper's 0.07 m, so no grasp type fits it; the green box is graspable.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  plate: {center: [0.4, 0.3, 0.11], size: [0.2, 0.2, 0.02]}
boxes:
  orange: {size: [0.09, 0.09, 0.09], color: orange}
  green: {size: [0.045, 0.045, 0.08], color: green}
poses:
  table-1: {surface: table, x: 0.45, y: -0.15}
  table-2: {surface: table, x: 0.3, y: -0.3}
  on-plate: {surface: plate, x: 0.4, y: 0.3}
  spare-1: {surface: table, x: 0.3, y: 0.05}
