# Reorder, 4 boxes, tight spacing: the cupboards of Reorder-5 (shelf tops at z = 0.10 and
# 0.36), but each shelf holds a row of four poses only 0.095 m apart: an open finger then
# passes a neighbour with about 6 mm to spare, and the boxes on the lower shelf can leave only
# by a grasp from the front.
table:
  size: [2.0, 2.0, 0.05]
surfaces:
  a-low: {center: [0.5, 0.3, 0.09], size: [0.18, 0.4, 0.02]}
  a-up: {center: [0.5, 0.3, 0.35], size: [0.18, 0.4, 0.02]}
  b-low: {center: [0.5, -0.3, 0.09], size: [0.18, 0.4, 0.02]}
  b-up: {center: [0.5, -0.3, 0.35], size: [0.18, 0.4, 0.02]}
boxes:
  red: {size: [0.05, 0.05, 0.12], color: red}
  green: {size: [0.045, 0.045, 0.1], color: green}
  blue: {size: [0.05, 0.05, 0.14], color: blue}
  orange: {size: [0.05, 0.05, 0.08], color: orange}
poses:
  a-low-1: {surface: a-low, x: 0.5, y: 0.1575}
  a-low-2: {surface: a-low, x: 0.5, y: 0.2525}
  a-low-3: {surface: a-low, x: 0.5, y: 0.3475}
  a-low-4: {surface: a-low, x: 0.5, y: 0.4425}
  a-up-1: {surface: a-up, x: 0.5, y: 0.1575}
  a-up-2: {surface: a-up, x: 0.5, y: 0.2525}
  a-up-3: {surface: a-up, x: 0.5, y: 0.3475}
  a-up-4: {surface: a-up, x: 0.5, y: 0.4425}
  b-low-1: {surface: b-low, x: 0.5, y: -0.4425}
  b-low-2: {surface: b-low, x: 0.5, y: -0.3475}
  b-low-3: {surface: b-low, x: 0.5, y: -0.2525}
  b-low-4: {surface: b-low, x: 0.5, y: -0.1575}
  b-up-1: {surface: b-up, x: 0.5, y: -0.4425}
  b-up-2: {surface: b-up, x: 0.5, y: -0.3475}
  b-up-3: {surface: b-up, x: 0.5, y: -0.2525}
  b-up-4: {surface: b-up, x: 0.5, y: -0.1575}
