# A two-level rack in front of the robot (lower level top z = 0.10, upper level top z = 0.36,
# bottom 0.34) and the counter (the table) beside it. On the lower level the jar is hemmed in by
# the can 0.075 m beside it: no finger fits between them, and no grasp from above fits under the
# upper level. The tin stands on the counter.
table: {size: [1.6, 1.6, 0.05]}
surfaces:
  rack-low: {center: [0.55, 0.0, 0.09], size: [0.18, 0.44, 0.02], color: brown}
  rack-up: {center: [0.55, 0.0, 0.35], size: [0.18, 0.44, 0.02], color: brown}
boxes:
  jar: {size: [0.05, 0.05, 0.11], color: blue}
  can: {size: [0.05, 0.05, 0.09], color: gray}
  tin: {size: [0.055, 0.055, 0.08], color: orange}
poses:
  low-1: {surface: rack-low, x: 0.55, y: 0.1}
  low-2: {surface: rack-low, x: 0.55, y: 0.025}
  low-3: {surface: rack-low, x: 0.55, y: -0.12}
  up-1: {surface: rack-up, x: 0.55, y: 0.1}
  up-2: {surface: rack-up, x: 0.55, y: -0.1}
  counter-1: {surface: table, x: 0.35, y: 0.35}
  counter-2: {surface: table, x: 0.35, y: -0.35}
