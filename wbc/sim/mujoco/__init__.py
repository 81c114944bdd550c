"""The MuJoCo side of ``plant.engine: mujoco`` (the optional extra ``wbc[mujoco]``).

:mod:`wbc.sim.mujoco.model` builds the MuJoCo model of a scenario's plant (the robot from its
URDF, the surface, the obstacles and the tool's contact points, with the contact's stiffness and
damping mapped from ``K_e``); :mod:`wbc.sim.mujoco_plant` steps it behind the plant's interface.
Nothing here is imported unless a scenario asks for the engine.
"""
