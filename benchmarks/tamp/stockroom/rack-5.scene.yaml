# A wider two-level rack in front of the robot (lower level top z = 0.10, upper level top
# z = 0.36, bottom 0.34) and three counter slots. On the lower level the jar is hemmed in by
# the can 0.075 m beside it; no grasp from above fits under the upper level.
table: {size: [1.6, 1.6, 0.05]}
surfaces:
  rack-low: {center: [0.55, 0.0, 0.09], size: [0.18, 0.62, 0.02], color: brown}
  rack-up: {center: [0.55, 0.0, 0.35], size: [0.18, 0.62, 0.02], color: brown}
boxes:
  jar: {size: [0.05, 0.05, 0.11], color: blue}
  can: {size: [0.05, 0.05, 0.09], color: gray}
  soap: {size: [0.04, 0.06, 0.07], color: white}
  tin: {size: [0.055, 0.055, 0.08], color: orange}
  cup: {size: [0.045, 0.045, 0.09], color: red}
poses:
  low-1: {surface: rack-low, x: 0.55, y: 0.22}
  low-2: {surface: rack-low, x: 0.55, y: 0.145}
  low-3: {surface: rack-low, x: 0.55, y: -0.05}
  low-4: {surface: rack-low, x: 0.55, y: -0.2}
  up-1: {surface: rack-up, x: 0.55, y: 0.2}
  up-2: {surface: rack-up, x: 0.55, y: 0.0}
  up-3: {surface: rack-up, x: 0.55, y: -0.2}
  counter-1: {surface: table, x: 0.35, y: 0.4}
  counter-2: {surface: table, x: 0.35, y: -0.4}
  counter-3: {surface: table, x: 0.28, y: 0.0}
