# How the symbols of domain.pddl map to geometry (README, "Writing your own pick/place domain").
# Parameters are written with their '?', quoted: YAML reads an unquoted ?b in a {...} mapping
# as a key marker. A bare name (object: b) works too.
actions:
  pick:  {kind: pick,  object: "?b", grasp: "?g", pose: "?p"}
  place: {kind: place, object: "?b", grasp: "?g", pose: "?p"}
located: {predicate: at, object: 1, pose: 2}       # (at ?b ?p): argument positions, from 1
holding: {predicate: holding, object: 1, grasp: 2} # (holding ?b ?g)
grasps: {top-x: top_x, top-y: top_y, front: front, rear: rear, left: left, right: right}
a0: &a0 [x]
a1: &a1 [*a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0, *a0]
a2: &a2 [*a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1, *a1]
a3: &a3 [*a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2, *a2]
a4: &a4 [*a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3, *a3]
a5: &a5 [*a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4, *a4]
a6: &a6 [*a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5, *a5]
a7: &a7 [*a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6, *a6]
