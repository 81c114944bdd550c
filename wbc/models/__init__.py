"""Robot models written from papers (kinematics, paper-form dynamics, Pinocchio builders)."""

from wbc.models.gierlak2021 import (
    TABLE_A1,
    GierlakParameters,
    build_model,
    fit_inertial_parameters,
    fit_report,
    write_urdf,
)
from wbc.models.gierlak2021_regressor import (
    N_PARAMETER_NAMES,
    TAU_PARAMETER_NAMES,
    regressor_n,
    regressor_tau,
)

__all__ = [
    "N_PARAMETER_NAMES",
    "TABLE_A1",
    "TAU_PARAMETER_NAMES",
    "GierlakParameters",
    "build_model",
    "fit_inertial_parameters",
    "fit_report",
    "regressor_n",
    "regressor_tau",
    "write_urdf",
]
