"""The learning side: scenes, labels, AFP-Net; knows no PDDL.

OpenMP's default wait policy makes idle torch threads spin; on a machine whose cores are busy
with other work (parallel labelling, other users) spinning threads slow training many times
over (bench/RESULTS.md has the figures), and PASSIVE removes that. The policy is read when
torch's OpenMP runtime loads, so it is set here, before `learn.model` imports torch, unless the
user already chose one.
"""

import os as _os

_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
