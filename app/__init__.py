"""The command line (``stable-support``) and the paper-style figures.

``stable_support.app.figures`` needs only the planner (and matplotlib); the planner-only
commands (``plan``, ``regions``, ``figures``) import neither mujoco nor gymnasium.
"""
