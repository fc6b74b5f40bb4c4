# A shelf 0.10 m above the table: the 0.12 m box cannot stand under it.
surfaces:
  shelf: {center: [0.45, 0.0, 0.11], size: [0.2, 0.3, 0.02]}
boxes:
  short: {size: [0.05, 0.05, 0.06]}
  tall: {size: [0.05, 0.05, 0.12]}
poses:
  open: {surface: table, x: 0.4, y: 0.3}
  under: {surface: table, x: 0.45, y: 0.0}
