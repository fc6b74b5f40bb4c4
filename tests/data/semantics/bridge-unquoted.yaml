# unquoted ?names, as YAML would otherwise reject them
actions:
  pick:  {kind: pick,  object: ?b, grasp: ?g, pose: ?p}
  place: {kind: place, object: ?b, grasp: ?g, pose: ?p}
located: {predicate: at, object: 1, pose: 2}
holding: {predicate: holding, object: 1, grasp: 2}
grasps: {top-x: top_x, top-y: top_y, front: front, rear: rear, left: left, right: right}
