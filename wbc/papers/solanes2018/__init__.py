"""Solanes et al. 2018, sliding-mode task priority with adaptive switching gains, as a pack.

The generic wings hold the paper's laws where they are general (the sliding-mode force task and
the switching-gain updater, eq. (9)-(22), serve any stack); this pack holds what is the paper's
own: :mod:`.cac` (the conventional admittance controller of Section 7 tuned from the claims),
:mod:`.gains` (the gain adaptation's claims, Section 3.6 and 6.2) and :mod:`.claims` (Section
6-7's claims as functions the tests and the studies check).
:mod:`.eq17` checks eq. (17) at every tick against the adapted gains (columns and metrics).
"""

from wbc.runs.metric_registry import METRICS
from wbc.studies.registry import STUDIES

for _study in ("cac_tune", "jacobian_error", "lateral", "reorient", "filter", "face"):
    STUDIES.register_lazy(f"solanes2018_{_study}", f"{__name__}.studies.fidelity")
for _study in ("gain_convergence", "asg_fsg", "dynamic", "noise", "eq21"):
    STUDIES.register_lazy(f"solanes2018_{_study}", f"{__name__}.studies.gains")
METRICS.register_lazy("solanes2018_eq17", f"{__name__}.eq17")
for _study in (
    "obstacle_position",
    "switching_laws",
    "lifted_target",
    "cac_large_gains",
    "bandwidths",
    "active_phases",
):  # one module each, named as the study
    STUDIES.register_lazy(f"solanes2018_{_study}", f"{__name__}.studies.{_study}")
