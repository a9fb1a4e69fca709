"""The closed-loop engine: a plant in MuJoCo, a controller, a reference and disturbances, stepped together.

One closed loop (:mod:`.core`) over a small backend interface (:mod:`.backends`): one
``MjData`` for a single run (:mod:`.loop`, its whole log in memory or streamed to
disk) and ``mujoco.batch`` for many runs of one structure (:mod:`.batch`, each member
bit-identical to the same run alone, or on threads through the compiled loop of
:mod:`.compiled`, which runs whole control periods in numba where every part of a run
has a compiled form); :mod:`.recording` takes the rows. The engine
sits above the plants, controllers and signals it drives, and below everything that
reads its log (metrics, plots, video, reports). See docs/engine.md.
"""
