"""Scenario files: the schema, loading, and building the runtime objects of a run.

A scenario is one YAML file (see docs/scenarios.md, "The scenario format"). Loading it is two
steps, and both report problems the same way, as a :class:`ScenarioError` that
prints as one line ``FILE: FIELD: what was expected``:

1. :func:`load_scenario` parses the YAML and validates its structure with pydantic
   (types, ranges, unknown keys are errors) (:mod:`.schema`, :mod:`.loading`);
2. :func:`build` compiles the MJCF model, builds the analytic plant, the
   controller, the reference and the disturbances, and checks everything that
   needs the model: parameter, body and camera names, the variables used in
   expressions, the length of the initial state (:mod:`.building`).

``rms_of`` noise levels are measured on other scenarios' runs before the build
(:mod:`.noise_levels`). Disturbance, reference and signal kinds are registered
(:data:`fuzzy_sm.registry.DISTURBANCES`, ``REFERENCES``, ``SIGNALS``) by
:mod:`.disturbances`, :mod:`.references` and :mod:`.signals`, each beside its
config and builder; the schema's :class:`Scenario` model is made from the registries.
"""

from .building import MEMORY_PER_SAMPLE, Setup, build
from .context import BuildContext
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
from .noise_levels import measure_levels, reference_rms, rms_references
from .schema import MAX_STEPS, MAX_SUBSTEPS, ScenarioFields, scenario_model, validate_scenario

__all__ = ["MAX_STEPS", "MAX_SUBSTEPS", "MEMORY_PER_SAMPLE", "BuildContext", "LoadedScenario", "Scenario", "ScenarioError",
           "ScenarioFields", "Setup", "build", "load_scenario", "load_scenario_data", "load_scenario_text",
           "measure_levels", "reference_rms", "rms_references", "scenario_model", "validate_scenario"]


def __getattr__(name: str):
    if name == "Scenario":  # the model of the kinds registered now (a plugin may add kinds)
        return scenario_model()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
