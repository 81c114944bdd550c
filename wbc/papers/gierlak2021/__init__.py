"""Gierlak 2021, cooperative position/force control with adaptation, as a pack.

Modules: :mod:`.model` (the 3-DOF arm of Table A1: kinematics, the paper-form dynamics, the
Pinocchio builder and URDF writer), :mod:`.regressor` (the regressors of eq. (A11)-(A12)),
:mod:`.cooperative_force` (the control law, eq. (14)-(20), as a task), :mod:`.parameter_adaptation`
(the adaptation law, eq. (A29)-(A31), as an updater) and :mod:`.claims` (the paper's claims as
functions the tests and the studies check), :mod:`.figures` (Fig. 9-13 of a run), :mod:`.metrics`
(the errors of Fig. 12 as numbers). Importing the pack registers its entries lazily.
"""

from wbc.control.tasks import TASKS
from wbc.control.updaters import UPDATERS
from wbc.runs.metric_registry import METRICS
from wbc.studies.registry import STUDIES, SWEEP_FIGURES
from wbc.viz.figure_registry import FIGURES

TASKS.register_lazy("cooperative_force", f"{__name__}.cooperative_force")
UPDATERS.register_lazy("parameter_adaptation", f"{__name__}.parameter_adaptation")
for _figure in ("gierlak_delta", "gierlak_control", "gierlak_parameters"):
    FIGURES.register_lazy(_figure, f"{__name__}.figures")
METRICS.register_lazy("gierlak2021", f"{__name__}.metrics")

SWEEP_FIGURES.register_lazy("gierlak2021_fig14", f"{__name__}.fig14")
for _study in ("adaptation", "disturbance", "stiffness", "defects", "fig10", "fig14", "remark1"):
    STUDIES.register_lazy(f"gierlak2021_{_study}", f"{__name__}.studies")
