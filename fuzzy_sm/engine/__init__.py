"""The closed-loop engine: a plant in MuJoCo, a controller, a reference and disturbances, stepped together.

:mod:`.loop` runs one simulation (its log in memory or streamed to disk) and
:mod:`.batch` many of one model on ``mujoco.batch``, each member bit-identical to
the same run alone. The engine sits above the plants, controllers and signals it
drives, and below everything that reads its log (metrics, plots, video, reports).
"""
