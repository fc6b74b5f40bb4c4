# How the stockroom's symbols map to geometry: take is a pick, stow a place (their parameters
# come in another order; the binding names them), a slot is a pose and a hold a grasp type.
actions:
  take: {kind: pick, object: "?c", grasp: "?h", pose: "?s"}
  stow: {kind: place, object: "?c", grasp: "?h", pose: "?s"}
located: {predicate: stored, object: 1, pose: 2}    # (stored ?c ?s)
holding: {predicate: carrying, object: 1, grasp: 2} # (carrying ?c ?h)
grasps: {overhand: top_x, crosswise: top_y, facing: front, reverse: rear, leftward: left,
         rightward: right}
