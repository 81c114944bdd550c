r"""A compliant sheet under a stiff contact layer: the deflection that balances the face's points.

The Winkler surface of :mod:`wbc.sim.contact` puts every face point on its own spring
:math:`K_e w_i`, so a flat face's rotational stiffness is tied to the normal one,
:math:`K_e \sum_i w_i r_i^2` (:math:`K_e a^2 / 12` for a square face of side :math:`a`). A sheet
lying on a table is different: the sheet's support (the table, the sheet's bending, the fixture)
gives way as a whole, while the layer under the tool is locally stiff. Here the sheet is a
massless plate on a spring :math:`K_s`, and each face point presses it through a local spring
:math:`k_l w_i`. With :math:`\delta_i` a point's penetration below the undeflected surface and
:math:`s \ge 0` the sheet's deflection, the local compression is :math:`(\delta_i - s)_+` and the
sheet is in equilibrium where

.. math::  K_s\, s = k_l \sum_i w_i\, (\delta_i - s)_+ ,

which is also the minimum over :math:`s` of the elastic energy

.. math::  E(\delta) = \tfrac12 K_s s^2 + \tfrac12 k_l \sum_i w_i (\delta_i - s)_+^2 ,

so the point forces :math:`k_l w_i (\delta_i - s)_+ = \partial E / \partial \delta_i` (envelope
theorem) keep the contact conservative. With every point in contact, :math:`s = k_l \bar\delta /
(K_s + k_l)` with :math:`\bar\delta = \sum_i w_i \delta_i`, and the total force is
:math:`K_s k_l / (K_s + k_l)\, \bar\delta`: choosing

.. math::  K_s = \frac{K_e\, k_l}{k_l - K_e} \qquad (k_l > K_e)

keeps the normal stiffness :math:`K_e` of the Winkler surface, while a tilt of the face meets the
local stiffness, :math:`k_l \sum_i w_i r_i^2`.

The left-hand side grows and the right-hand side falls with :math:`s`, so the root is unique and
is found exactly: with the penetrations in decreasing order, the points in contact are the first
:math:`m`, for the smallest :math:`m` whose root
:math:`s_m = k_l \sum_{j \le m} w_j \delta_j / (K_s + k_l \sum_{j \le m} w_j)` leaves the next
point out of contact (:math:`s_m \ge \delta_{m+1}`).

:func:`sheet_deflection` is compiled (``src/contact_law.cpp``, in ``wbc._core``): the contact law
(:func:`wbc.sim.contact_kernel.contact_step`) runs it between the face points' penetrations and
their forces, and the function here is its Python face, the same code.
"""

from __future__ import annotations

import numpy as np


def sheet_spring(k_normal: float, k_local: float) -> float:
    """The sheet's support stiffness ``K_s`` [N/m] that keeps a flat face's normal stiffness.

    Args:
        k_normal: normal stiffness ``K_e`` of the face pressing the sheet [N/m].
        k_local: stiffness ``k_l`` of the local layer under the face [N/m], above ``k_normal``.

    Returns:
        ``K_e k_l / (k_l - K_e)`` [N/m] (series combination with ``k_l`` gives ``K_e``).

    Raises:
        ValueError: ``k_local`` is not above ``k_normal``.
    """
    if not k_local > k_normal > 0:
        raise ValueError(
            f"the local stiffness ({k_local:g} N/m) must be above the surface stiffness "
            f"({k_normal:g} N/m): the sheet's spring is in series with it"
        )
    return k_normal * k_local / (k_local - k_normal)


def sheet_deflection(
    penetration: np.ndarray, weights: np.ndarray, k_local: float, k_sheet: float
) -> float:
    """The sheet's deflection ``s`` [m] that balances the face points pressing it.

    Args:
        penetration: penetration ``delta_i`` of each face point below the undeflected surface
            (N,) [m] (> 0: below it).
        weights: the points' area weights ``w_i`` (N,) [-], positive.
        k_local: the local layer's stiffness ``k_l`` [N/m] (point ``i``: ``k_l w_i``).
        k_sheet: the sheet's support stiffness ``K_s`` [N/m].

    Returns:
        ``s >= 0`` with ``K_s s = k_l sum_i w_i max(0, delta_i - s)`` (0 when no point is below
        the surface).

    Raises:
        ValueError: ``weights`` is not of the shape of ``penetration`` (a 1-D array).
    """
    from wbc._core import sheet_deflection as compiled  # the contact law's own

    return compiled(
        np.ascontiguousarray(penetration, dtype=float),
        np.ascontiguousarray(weights, dtype=float),
        float(k_local),
        float(k_sheet),
    )
