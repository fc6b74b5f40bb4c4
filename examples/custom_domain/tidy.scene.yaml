# The scene of tidy.pddl: a counter (the table) and a shelf above it, in front of the robot.
table: {size: [1.6, 1.6, 0.05]}
surfaces:
  shelf: {center: [0.55, 0.0, 0.30], size: [0.25, 0.50, 0.02], color: white}
boxes:
  mug: {size: [0.05, 0.05, 0.09], color: blue}
  tin: {size: [0.06, 0.06, 0.10], color: orange}
poses:
  counter-left: {surface: table, x: 0.40, y: 0.25}
  counter-right: {surface: table, x: 0.40, y: -0.25}
  shelf-middle: {surface: shelf, x: 0.55, y: 0.0}
