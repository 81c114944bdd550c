"""The control wing: the controller's tick, the task stack and its problem, and what fills it.

Tasks, updaters, references and formulations; it imports the core, the model and the solvers.
"""
