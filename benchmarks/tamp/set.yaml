# The TAMP benchmark set: every problem, where its files are (paths from the repository root),
# what it tests, whether a feasible plan exists, and the outcome measured with
#   afp-pddl plan DOMAIN PROBLEM --predictor P --seed 0 --time-limit 120 --stats s.json
# (OMP_NUM_THREADS=1, one run at a time on a 2-core machine shared with other jobs; exit 0:
# plan, 1: no plan, 3: time limit; null: not measured). A problem's scene is PROBLEM.scene.yaml
# next to it and its bridge is bridge.yaml next to its domain. See INDEX.md.
problems:
  - name: reorder-2
    domain: domains/pick-place/domain.pddl
    problem: domains/pick-place/reorder-2.pddl
    task: reorder
    feasible: true
    tests: "bundled: two boxes between two cupboards; lower shelves refuse grasps from above"
    outcome:
      none: null
      afpnet: null
  - name: unpack-2
    domain: domains/pick-place/domain.pddl
    problem: domains/pick-place/unpack-2.pddl
    task: unpack
    feasible: true
    tests: "bundled: two boxes from a tray to under a long shelf (side grasps only there)"
    outcome:
      none: null
      afpnet: null
  - name: swap-2
    domain: domains/pick-place/domain.pddl
    problem: domains/pick-place/swap-2.pddl
    task: swap
    feasible: true
    tests: "bundled: two boxes swap poses through a spare pose"
    outcome:
      none: null
      afpnet: null
  - name: reorder-5
    domain: domains/pick-place/domain.pddl
    problem: domains/pick-place/reorder-5.pddl
    task: reorder
    feasible: true
    tests: "bundled: the paper's Reorder-5"
    outcome:
      none: null
      afpnet: null
  - name: unpack-5
    domain: domains/pick-place/domain.pddl
    problem: domains/pick-place/unpack-5.pddl
    task: unpack
    feasible: true
    tests: "bundled: the paper's Unpack-5 (boxes packed close on the tray)"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 196, expanded_nodes: 1348, time_total: 76.6}
      afpnet: null
  - name: swap-5
    domain: domains/pick-place/domain.pddl
    problem: domains/pick-place/swap-5.pddl
    task: swap
    feasible: true
    tests: "bundled: the paper's Swap-5 (a cycle of five, one box under a plate)"
    outcome:
      none: null
      afpnet: null
  - name: reorder-10
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/reorder-10.pddl
    task: reorder
    feasible: true
    tests: "scale: ten boxes, rows of five 0.12 m apart on each shelf"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 46, expanded_nodes: 526, time_total: 16.5}
      afpnet: {exit: 3, status: "time limit", infeasible_task_plans: 33, expanded_nodes: 509, time_total: 120.0}
  - name: unpack-10
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/unpack-10.pddl
    task: unpack
    feasible: true
    tests: "scale: two trays of five boxes in a row (0.11 m apart) to under the long shelves on their sides; a side grasp from the robot's side of the row, slots that depend on the order"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 42, expanded_nodes: 422, time_total: 15.2}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 1, expanded_nodes: 152, time_total: 5.3}
  - name: swap-10
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/swap-10.pddl
    task: swap
    feasible: true
    tests: "scale: five pairs swap (plates at three heights, one box under a plate), two spares"
    outcome:
      none: {exit: 3, status: "time limit", infeasible_task_plans: 99, expanded_nodes: 9159, time_total: 121.5}
      afpnet: {exit: 3, status: "time limit", infeasible_task_plans: 0, expanded_nodes: 1539, time_total: 120.0}
  - name: reorder-high-3
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/reorder-high-3.pddl
    task: reorder
    feasible: true
    tests: "other shelf heights (tops at 0.05 and 0.45 m): grasps from above fit on the lower shelf, the upper one is high"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 5, expanded_nodes: 17, time_total: 6.2}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 4, expanded_nodes: 20, time_total: 18.4}
  - name: reorder-tight-4
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/reorder-tight-4.pddl
    task: reorder
    feasible: true
    tests: "tight spacing: poses 0.095 m apart, a finger passes a neighbour with ~6 mm to spare"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 3, expanded_nodes: 15, time_total: 31.7}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 0, expanded_nodes: 8, time_total: 17.7}
  - name: unpack-loose-3
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/unpack-loose-3.pddl
    task: unpack
    feasible: true
    tests: "loose spacing (0.15 m on the tray) and another shelf height (lower level top at 0.20 m)"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 8, expanded_nodes: 24, time_total: 9.0}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 18, expanded_nodes: 68, time_total: 22.4}
  - name: unpack-side-3
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/unpack-side-3.pddl
    task: unpack
    feasible: true
    tests: "a box under a shelf must leave by a side grasp to make room"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 127, expanded_nodes: 940, time_total: 95.4}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 104, expanded_nodes: 873, time_total: 92.9}
  - name: swap-high-3
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/swap-high-3.pddl
    task: swap
    feasible: true
    tests: "other plate heights (tops at 0.05 and 0.45 m), a cycle of three"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 3, expanded_nodes: 54, time_total: 5.7}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 0, expanded_nodes: 29, time_total: 3.7}
  - name: swap-side-4
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/swap-side-4.pddl
    task: swap
    feasible: true
    tests: "a box under a low plate (bottom at 0.16 m) leaves by a side grasp; two pairs swap"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 16, expanded_nodes: 218, time_total: 20.2}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 10, expanded_nodes: 279, time_total: 28.6}
  - name: infeasible-reach-2
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/infeasible-reach-2.pddl
    task: move
    feasible: false
    tests: "no plan: a box that must move stands 0.95 m away, out of reach"
    outcome:
      none: {exit: 1, status: "unsolvable", infeasible_task_plans: 18, expanded_nodes: 79, time_total: 1.7}
      afpnet: {exit: 1, status: "unsolvable", infeasible_task_plans: 18, expanded_nodes: 87, time_total: 4.7}
  - name: infeasible-wide-2
    domain: benchmarks/tamp/pick-place/domain.pddl
    problem: benchmarks/tamp/pick-place/infeasible-wide-2.pddl
    task: move
    feasible: false
    tests: "no plan: a box that must move is 0.09 m wide on every side (gripper: 0.07 m)"
    outcome:
      none: {exit: 1, status: "unsolvable", infeasible_task_plans: 18, expanded_nodes: 79, time_total: 2.4}
      afpnet: {exit: 1, status: "unsolvable", infeasible_task_plans: 18, expanded_nodes: 78, time_total: 7.4}
  - name: rack-3
    domain: benchmarks/tamp/stockroom/domain.pddl
    problem: benchmarks/tamp/stockroom/rack-3.pddl
    task: restock
    feasible: true
    tests: "another domain (STRIPS, free slots): a two-level rack, an item hemmed in by a neighbour, an item from the counter to under the upper level"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 12, expanded_nodes: 38, time_total: 4.0}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 4, expanded_nodes: 22, time_total: 7.0}
  - name: rack-5
    domain: benchmarks/tamp/stockroom/domain.pddl
    problem: benchmarks/tamp/stockroom/rack-5.pddl
    task: restock
    feasible: true
    tests: "another domain: a wider rack, five crates, the hemmed-in pair, a crate down from the upper level"
    outcome:
      none: {exit: 0, status: "solved", infeasible_task_plans: 35, expanded_nodes: 179, time_total: 33.4}
      afpnet: {exit: 0, status: "solved", infeasible_task_plans: 19, expanded_nodes: 102, time_total: 17.4}
  - name: rack-far-2
    domain: benchmarks/tamp/stockroom/domain.pddl
    problem: benchmarks/tamp/stockroom/rack-far-2.pddl
    task: restock
    feasible: false
    tests: "another domain, no plan: an item out of reach (0.95 m) must move into the rack"
    outcome:
      none: {exit: 1, status: "unsolvable", infeasible_task_plans: 27, expanded_nodes: 101, time_total: 15.3}
      afpnet: {exit: 1, status: "unsolvable", infeasible_task_plans: 26, expanded_nodes: 122, time_total: 19.4}
