"""Bringing a new arm: ``wbc robot init`` writes and checks a robot file from a URDF."""

from wbc.onboarding.command import InitResult, init_robot

__all__ = ["InitResult", "init_robot"]
