boxes:
  red: {size: [0.05, 0.05, 0.12]}
  green: {size: [0.05, 0.05, 0.08]}
poses:
  near-1: {surface: table, x: 0.40, y: 0.00}
  near-2: {surface: table, x: 0.43, y: 0.00}
  spare: {surface: table, x: 0.40, y: 0.20}
