"""The Solanes et al. (2018) studies at full length, registered in ``wbc study``.

:mod:`.fidelity` (Section 7 and 4.6.3: the CAC, Jacobian errors, lateral forces, turns, the
sensor filter, the face) and :mod:`.gains` (6.3-6.5 and 7.5: the switching gains).

One module per further claim, named as its study: :mod:`.obstacle_position` (6.2),
:mod:`.switching_laws` (7.2, Fig. 10a-b), :mod:`.lifted_target` (7.3, Fig. 11a),
:mod:`.cac_large_gains` (7.5), :mod:`.bandwidths` (4.6.3), :mod:`.active_phases` (6.5), with
the measures of "switching" in :mod:`.switching`.
"""
