"""Plant families: analytic plants identified by a model's structure, not by its name.

A family recognises an MJCF model from its kinematic tree (which joints, how they are
chained, which axes) and reads every parameter from the compiled model, so that a
model nobody here wrote gets an analytic plant too. Each family module has an
``identify_*(model)`` function returning the plant, or raising
:class:`~fuzzy_sm.plants.base.ModelStructureError` with a one-line reason.

* :mod:`.planar_arm`: the planar serial arm with two hinges (docs/models/planar_arm.md).
"""
