#!/usr/bin/env bash
# A client of `afp-pddl serve` in plain bash (coproc) and jq: any language that can write a
# line to a pipe and read one back can use the feasibility bridge.
#     examples/serve_client.sh [PROBLEM]      (PYTHON=... picks the interpreter)
set -euo pipefail
D="$(dirname "$0")/../domains/pick-place"
coproc SERVER { "${PYTHON:-python3}" -m afp_pddl.cli.main serve "$D/domain.pddl" "$D/${1:-reorder-2}.pddl" 2>/dev/null; }
ask() { echo "$1" >&"${SERVER[1]}"; read -r reply <&"${SERVER[0]}"; }   # sets $reply
show() { jq -r "$1" <<<"$reply"; }

blind='["(pick red top-x a-low-1)","(place red top-x b-up-1)","(pick green front a-up-1)","(place green front b-low-1)"]'
ask '{"id":1,"op":"predict","actions":["(pick red top-x a-low-1)","(pick red front a-low-1)"]}'
show '"p(pick red top-x) = \(.p[0]), p(pick red front) = \(.p[1])"'
ask "{\"id\":2,\"op\":\"score\",\"plan\":$blind}"
show '"blind plan: log p = \(.log_p), first doubtful step \(.first_below)"'
ask "{\"id\":3,\"op\":\"repair\",\"plan\":$blind}"
fixed=$(show '.plan | tojson')
show '"repaired: \(.plan | join(" "))"'
ask "{\"id\":4,\"op\":\"verify\",\"plan\":$fixed,\"seed\":0}"
show '"verified: feasible=\(.feasible) reaches_goal=\(.reaches_goal)"'
ask '{"id":5,"op":"predict","actions":["(fly red)"]}'
show '"error: \(.error.code): \(.error.message)"'
ask '{"id":6,"op":"shutdown"}'
wait "$SERVER_PID"
