# The counter domain's symbols in geometric terms. Parameter order differs between grab and put
# on purpose: the binding names them.
actions:
  grab: {kind: pick,  object: "?i", grasp: "?a", pose: "?s"}
  put:  {kind: place, object: "?i", grasp: "?a", pose: "?s"}
located: {predicate: on-spot, object: 1, pose: 2}    # (on-spot ?i ?s)
holding: {predicate: in-hand, object: 1, grasp: 2}   # (in-hand ?i ?a)
grasps: {overhead: top_x, across: top_y, frontal: front, behind: rear, port: left,
         starboard: right}
