"""The Solanes et al. (2018) studies at full length, registered in ``wbc study``.

:mod:`.fidelity` (Section 7 and 4.6.3: the CAC, Jacobian errors, lateral forces, turns, the
sensor filter, the face) and :mod:`.gains` (6.3-6.5 and 7.5: the switching gains).
"""
