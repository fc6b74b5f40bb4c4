# How the symbols of domain.pddl map to geometry: the binding of domains/pick-place/bridge.yaml
# (the clear facts say nothing the located facts do not already say, so they are not bound).
# Parameters are written with their '?', quoted: YAML reads an unquoted ?b in a {...} mapping
# as a key marker.
actions:
  pick:  {kind: pick,  object: "?b", grasp: "?g", pose: "?p"}
  place: {kind: place, object: "?b", grasp: "?g", pose: "?p"}
located: {predicate: at, object: 1, pose: 2}       # (at ?b ?p): argument positions, from 1
holding: {predicate: holding, object: 1, grasp: 2} # (holding ?b ?g)
grasps: {top-x: top_x, top-y: top_y, front: front, rear: rear, left: left, right: right}
