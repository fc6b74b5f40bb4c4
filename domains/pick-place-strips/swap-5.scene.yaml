# Swap, 5 boxes: boxes on the table and on raised plates swap poses; every goal pose is
# occupied at the start, so the spare poses on the table are needed in between.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  plate-left:
    center: [0.35, 0.35, 0.11]
    size: [0.2, 0.2, 0.02]
  plate-right:
    center: [0.4, -0.35, 0.24]
    size: [0.2, 0.2, 0.02]
  plate-high:
    center: [0.6, 0.05, 0.33]
    size: [0.18, 0.18, 0.02]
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
  on-left: {surface: plate-left, x: 0.35, y: 0.35}
  on-high: {surface: plate-high, x: 0.6, y: 0.05}
  on-right: {surface: plate-right, x: 0.4, y: -0.35}
  under-right: {surface: table, x: 0.4, y: -0.35}
  table-front: {surface: table, x: 0.3, y: -0.05}
  spare-1: {surface: table, x: 0.5, y: 0.15}
  spare-2: {surface: table, x: 0.25, y: 0.2}
  spare-3: {surface: table, x: 0.55, y: -0.12}
