"""The model wing: the robot, its servo and tool shape, the snapshot and the angle conventions.

It imports only the core.
"""
