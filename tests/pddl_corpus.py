"""The vendored IPC corpus (benchmarks/pddl/ in the checkout) as test data: problems, their domain
files, and the optimal costs and Fast Downward counts that its INDEX.md lists (parsed from
INDEX.md itself)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

CORPUS = Path(__file__).resolve().parents[1] / "benchmarks" / "pddl"


@dataclass(frozen=True)
class CorpusProblem:
    domain_name: str
    domain: Path
    problem: Path
    optimal: int | None
    fd_ops: int | None
    fd_facts: int | None

    @property
    def id(self) -> str:
        return f"{self.domain_name}/{self.problem.name}"


_ROW = re.compile(r"^\|\s*`([^`]+)`\s*\|\s*`([^`]+)`\s*\|([^|]*)\|([^|]*)\|([^|]*)\|([^|]*)\|"
                  r"([^|]*)\|")


def corpus_problems() -> list[CorpusProblem]:
    """Every problem of INDEX.md, in its order."""
    index = CORPUS / "INDEX.md"
    if not index.exists():
        return []
    out = []
    section = None
    for line in index.read_text(encoding="utf-8").splitlines():
        if line.startswith("## "):
            section = line[3:].strip()
            continue
        m = _ROW.match(line)
        if not m or section is None:
            continue
        prob, dom, _bytes, optimal, _search, _val, fd = (g.strip() for g in m.groups())
        opt = re.match(r"^(\d+)", optimal)
        fdm = re.match(r"^(\d+)/(\d+)$", fd)
        out.append(CorpusProblem(section, CORPUS / section / dom, CORPUS / section / prob,
                                 int(opt.group(1)) if opt else None,
                                 int(fdm.group(1)) if fdm else None,
                                 int(fdm.group(2)) if fdm else None))
    return out


PROBLEMS = corpus_problems()


_PLANS: dict[str, object] = {}


def gbfs_result(p: CorpusProblem):
    """The planner's default (GBFS) result on a corpus problem, computed once per test run and
    shared by the test files that check its plans."""
    if p.id not in _PLANS:
        from afp_pddl.planning.planner import plan
        _PLANS[p.id] = plan(p.domain, p.problem, time_limit=60)
    return _PLANS[p.id]
