"""Scenario files: the schema, loading, and building the runtime objects of a run.

A scenario is one YAML file (see README, "Scenario format"). Loading it is two
steps, and both report problems the same way, as a :class:`ScenarioError` that
prints as one line ``FILE: FIELD: what was expected``:

1. :func:`load_scenario` parses the YAML and validates its structure with pydantic
   (types, ranges, unknown keys are errors) (:mod:`.schema`, :mod:`.loading`);
2. :func:`build` compiles the MJCF model, builds the analytic plant, the
   controller, the reference and the disturbances, and checks everything that
   needs the model: parameter, body and camera names, the variables used in
   expressions, the length of the initial state (:mod:`.building`).

``rms_of`` noise levels are measured on other scenarios' runs (:mod:`.noise_levels`).
"""

from .building import MEMORY_PER_SAMPLE, Setup, build
from .errors import ScenarioError, _shown
from .loading import (
    LoadedScenario,
    _field,
    _message,
    _unprintable_key,
    _validation_error,
    load_scenario,
    load_scenario_data,
    load_scenario_text,
)
from .noise_levels import reference_rms
from .schema import MAX_STEPS, MAX_SUBSTEPS, Scenario

__all__ = ["MAX_STEPS", "MAX_SUBSTEPS", "MEMORY_PER_SAMPLE", "LoadedScenario", "Scenario", "ScenarioError", "Setup",
           "build", "load_scenario", "load_scenario_data", "load_scenario_text", "reference_rms"]
