# A box wider than the gripper's opening (0.07 m) on both horizontal sides.
boxes:
  crate: {size: [0.09, 0.08, 0.1]}
poses:
  p1: {surface: table, x: 0.4, y: 0.0}
