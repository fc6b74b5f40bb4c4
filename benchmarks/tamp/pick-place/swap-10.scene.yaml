# Swap, 10 boxes: five pairs of boxes swap poses: on a low plate and on the table, on a plate and
# under it (where top grasps do not fit), on a high plate and on the table, two on the table, on
# a back plate and on the table. Every goal pose is occupied at the start, so the two spare poses
# on the table are needed in between.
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
  plate-back:
    center: [0.65, -0.2, 0.15]
    size: [0.16, 0.16, 0.02]
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.08], color: green}
  blue: {size: [0.04, 0.04, 0.09], color: blue}
  magenta: {size: [0.05, 0.05, 0.1], color: magenta}
  orange: {size: [0.055, 0.055, 0.07], color: orange}
  cyan: {size: [0.045, 0.045, 0.1], color: cyan}
  yellow: {size: [0.05, 0.05, 0.09], color: yellow}
  purple: {size: [0.04, 0.04, 0.11], color: purple}
  brown: {size: [0.05, 0.05, 0.08], color: brown}
  gray: {size: [0.045, 0.045, 0.12], color: gray}
poses:
  on-left: {surface: plate-left, x: 0.35, y: 0.35}
  table-1: {surface: table, x: 0.25, y: 0.15}
  on-right: {surface: plate-right, x: 0.4, y: -0.35}
  under-right: {surface: table, x: 0.4, y: -0.35}
  on-high: {surface: plate-high, x: 0.6, y: 0.05}
  table-2: {surface: table, x: 0.45, y: -0.05}
  table-3: {surface: table, x: 0.3, y: -0.15}
  table-4: {surface: table, x: 0.55, y: 0.25}
  on-back: {surface: plate-back, x: 0.65, y: -0.2}
  table-5: {surface: table, x: 0.3, y: 0.0}
  spare-1: {surface: table, x: 0.45, y: 0.12}
  spare-2: {surface: table, x: 0.2, y: -0.3}
