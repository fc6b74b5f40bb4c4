# Reorder, 3 boxes, other shelf heights: two cupboards (left y = +0.30, right y = -0.30) whose
# shelves have their tops at z = 0.05 and z = 0.45; the gap between them is tall enough for
# a grasp from above on the lower shelf, and the upper shelf is near the top of the arm's reach.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  a-low: {center: [0.5, 0.3, 0.04], size: [0.18, 0.4, 0.02]}
  a-up: {center: [0.5, 0.3, 0.44], size: [0.18, 0.4, 0.02]}
  b-low: {center: [0.5, -0.3, 0.04], size: [0.18, 0.4, 0.02]}
  b-up: {center: [0.5, -0.3, 0.44], size: [0.18, 0.4, 0.02]}
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.1], color: green}
  blue: {size: [0.05, 0.05, 0.14], color: blue}
poses:
  a-low-1: {surface: a-low, x: 0.5, y: 0.18}
  a-low-2: {surface: a-low, x: 0.5, y: 0.3}
  a-low-3: {surface: a-low, x: 0.5, y: 0.42}
  a-up-1: {surface: a-up, x: 0.5, y: 0.18}
  a-up-2: {surface: a-up, x: 0.5, y: 0.3}
  a-up-3: {surface: a-up, x: 0.5, y: 0.42}
  b-low-1: {surface: b-low, x: 0.5, y: -0.42}
  b-low-2: {surface: b-low, x: 0.5, y: -0.3}
  b-low-3: {surface: b-low, x: 0.5, y: -0.18}
  b-up-1: {surface: b-up, x: 0.5, y: -0.42}
  b-up-2: {surface: b-up, x: 0.5, y: -0.3}
  b-up-3: {surface: b-up, x: 0.5, y: -0.18}
