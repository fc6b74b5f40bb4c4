"""The TAMP search's tree: a node (`TampNode`, a state reached by one action sequence), a child
known but not yet a node (`SearchEdge`), and children queued before their p is known
(`PendingChildren`, for lazy prediction). `afp_pddl.tamp.search` builds and orders them."""

from __future__ import annotations

from dataclasses import dataclass, field

from afp_pddl.planning.task import Operator


@dataclass(eq=False)
class TampNode:
    """A state reached by one action sequence (the tree node of the paper)."""

    state: int
    parent: TampNode | None
    op: Operator | None
    depth: int
    p: float = 1.0
    risk: float = 0.0  # -log of the predicted probability that the path to here is feasible
    children: list[TampNode] = field(default_factory=list)
    pruned: bool = False
    expanded: bool = False
    level: int = 0  # this node's own threshold level (`TampConfig.local_levels`)

    def path(self) -> list[TampNode]:
        """Root first: `path()[k]` is the node reached by step k (the root is [0])."""
        nodes = []
        n: TampNode | None = self
        while n is not None:
            nodes.append(n)
            n = n.parent
        nodes.reverse()
        return nodes

    def plan(self) -> list[Operator]:
        return [n.op for n in self.path()[1:] if n.op is not None]


@dataclass
class SearchEdge:
    """A child not yet a node: its key, parent, action and p."""

    key: tuple
    parent: TampNode
    op: Operator
    p: float


@dataclass
class PendingChildren:
    """Children of one node with the same cost, queued before their p is known (`lazy`): the
    ops, their successor states and the tie-break draws they were given when generated."""

    parent: TampNode
    ops: list[Operator] = field(default_factory=list)
    succs: list[int] = field(default_factory=list)
    draws: list[float] = field(default_factory=list)
