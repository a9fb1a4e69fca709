"""Building a run from a validated scenario, one section at a time: the plant, the simulation, the
controller, the actuators, the reference, the disturbances, the variations, the limits and the outputs (raises
:class:`ScenarioError`). References, disturbances and signals are built by their registered kinds
(:data:`~fuzzy_sm.registry.REFERENCES`, ``DISTURBANCES``, ``SIGNALS``), from a :class:`BuildContext`.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from pydantic import ValidationError

from .. import plants as plant_registry
from ..control import CONTROLLERS, Controller
from ..engine.loop import ClosedLoop
from ..files import available_memory
from ..metrics import metrics_of
from ..plants import ModelNotFoundError, ModelOrigin, ModelStructureError, Plant, model_files
from ..registry import DISTURBANCES, REFERENCES
from ..sim.disturbances import RUNTIME_KINDS, AccelerationDisturbance, DisturbanceSet
from ..sim.references import Constant, Reference
from ..sim.variations import ParameterSchedule, ParameterVariation
from .actuation import actuation as build_actuation, lag_model
from .context import BuildContext
from .errors import ScenarioError
from .loading import LoadedScenario, _validation_error
from .noise_levels import measure_levels, rms_references
from .schema import LimitConfig, SimulationConfig
from .sensors import build_sensors


@dataclass
class Setup:
    """Everything a run needs, built from a scenario."""

    scenario: LoadedScenario
    model: mujoco.MjModel
    model_path: Path
    plant: Plant
    controller: Controller
    loop: ClosedLoop
    settling_band: dict[str, float]
    camera: str | None
    #: Whether the run draws random numbers (its results then depend on the seed).
    stochastic: bool = False
    #: Files the results depend on besides the scenario text (the model, referenced scenarios).
    dependencies: tuple[Path, ...] = ()
    #: ``trajectory.csv`` holds every ``csv_every``-th logged sample; ``None``: no ``trajectory.csv``.
    csv_every: int | None = 1
    #: The package the model was read from (``plant: {model: {dm_control: cartpole}}``), else ``None``.
    model_origin: ModelOrigin | None = None


def build(loaded: LoadedScenario, levels: Mapping[str, float] | None = None) -> Setup:
    """Turn a validated scenario into a ready :class:`~fuzzy_sm.engine.loop.ClosedLoop` (raises :class:`ScenarioError`).

    ``levels`` are its ``rms_of`` noise levels by field; by default they are measured first
    (:func:`~fuzzy_sm.scenario.noise_levels.measure_levels`, which runs the scenarios they name).
    """
    cfg, file = loaded.config, loaded.path

    def fail(field: str, message: str):
        raise ScenarioError(file, field, message)

    if levels is None:
        levels = measure_levels(loaded, _run)
    model_path, model, plant_cls, plant = _plant(cfg, file, fail)
    control_period = _simulation(cfg.simulation, model, fail)
    controller = _controller(cfg, file, model, plant_cls, control_period, fail)
    # A lag recompiles the model with MuJoCo's filter dynamics (the plant and controller were read from the
    # model without them: the analytic plant has no actuator state); everything after runs on it.
    model = lag_model(cfg.actuators, model_path, model, plant, fail, lambda lagged: (
        plant_registry.apply_parameters(lagged, plant_cls, cfg.plant.parameters),
        _simulation(cfg.simulation, lagged, fail)))
    actuation = build_actuation(cfg.actuators, model, plant, control_period, fail)
    if len(cfg.initial_state) != plant.n_states:
        fail("initial_state", f"expected {plant.n_states} values ({', '.join(plant.state_names)}), got {len(cfg.initial_state)}")
    context = BuildContext(file, model, plant, cfg.simulation.timestep, cfg.seed, levels)
    reference = _reference(cfg, context)
    disturbance_set = _disturbances(cfg, context)
    schedule = _variations(cfg, context, plant_cls)
    limits = _limits(cfg, plant, fail)
    sensors = build_sensors(cfg.sensors, model, control_period, cfg.seed, fail)
    if sensors is not None and (sensors.noise.any() or sensors.velocity_noise.any() or sensors.jitter_steps):
        context.random.append("sensors")
    bands, camera = _outputs(cfg, plant, model, fail)

    sim = cfg.simulation
    loop = ClosedLoop(model, plant, controller, reference, disturbance_set, np.array(cfg.initial_state),
                      sim.duration, control_period, limits, schedule, sensors, actuation)
    if not math.isclose(loop.n_control * loop.control_period, sim.duration, rel_tol=1e-9):
        fail("simulation.duration", f"expected a whole number of control periods ({loop.control_period} s)")
    _claims(cfg, plant, fail)
    # The model's <include>d files (dm_control's ./common) are part of it.
    dependencies = (*model_files(model_path), *(file.parent / r.scenario for r in rms_references(cfg).values()))
    return Setup(loaded, model, model_path, plant, controller, loop, bands, camera, bool(context.random),
                 tuple(Path(d).resolve() for d in dependencies), _csv_every(cfg, loop.control_period, fail),
                 plant_registry.model_origin(cfg.plant.model))


def _csv_every(cfg, control_period: float, fail) -> int | None:
    """Every how many logged samples ``trajectory.csv`` keeps one (docs/outputs.md, "Outputs")."""
    if cfg.outputs.csv is None:
        return None
    try:
        return cfg.outputs.csv.every(control_period)
    except ValueError as err:
        fail("outputs.csv.rate", str(err))


def _run(loaded: LoadedScenario):
    """The whole run of a scenario whose logged signal sizes another's noise."""
    return build(loaded).loop.run()


def _plant(cfg, file: Path, fail):
    """The model, compiled with the scenario's plant parameters, and its analytic plant."""
    reference = cfg.plant.model
    field = "plant.model" if isinstance(reference, str) else f"plant.model.{next(iter(reference))}"
    try:
        model_path = plant_registry.locate_model(reference, file.parent)
    except ModelNotFoundError as err:
        fail(field, str(err))
    try:
        model = mujoco.MjModel.from_xml_path(str(model_path))
    except ValueError as err:
        fail("plant.model", f"MuJoCo cannot compile {model_path.name}: {' '.join(str(err).split())}")
    try:
        plant_cls = plant_registry.plant_class(model)
    except ModelStructureError as err:
        fail("plant.model", str(err))
    for name, value in cfg.plant.parameters.items():
        if name not in plant_cls.parameters:
            fail(f"plant.{name}", f"unknown plant parameter; expected one of: {', '.join(plant_cls.parameters)}")
        problem = plant_cls.parameters[name].problem(value)
        if problem is not None:
            fail(f"plant.{name}", problem)
    plant_registry.apply_parameters(model, plant_cls, cfg.plant.parameters)
    try:
        plant = plant_cls.from_model(model)
    except ModelStructureError as err:
        fail("plant.model", f"{model_path.name} does not realise the analytic {plant_cls.model_name}: {err}")
    return model_path, model, plant_cls, plant


def _simulation(sim: SimulationConfig, model: mujoco.MjModel, fail) -> float:
    """Set the model's time step and integrator; the control period, checked."""
    control_period = sim.control_period or sim.timestep
    _check_run_size(sim, control_period, fail)
    model.opt.timestep = sim.timestep
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{sim.integrator.upper()}")
    ratio = control_period / sim.timestep
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        fail("simulation.control_period", f"expected a whole multiple of the time step {sim.timestep}")
    return control_period


def _controller(cfg, file: Path, model, plant_cls, control_period: float, fail) -> Controller:
    controller_cls = CONTROLLERS[cfg.controller["type"]]
    try:
        controller_config = controller_cls.Config.model_validate(cfg.controller)
    except ValidationError as err:
        raise _validation_error(file, err, "controller") from None
    # The controller gets its own copy of the analytic plant, from the model as it is
    # before the run with its `nominal` parameters applied: it never sees what the run
    # changes (time-varying masses) or what the scenario says it does not know.
    nominal = dict(getattr(controller_config, "nominal", {}) or {})
    for name, value in nominal.items():
        if name not in plant_cls.parameters:
            fail(f"controller.nominal.{name}", f"unknown plant parameter; expected one of: {', '.join(plant_cls.parameters)}")
        problem = plant_cls.parameters[name].problem(value)
        if problem is not None:
            fail(f"controller.nominal.{name}", problem)
    controller_model = copy.deepcopy(model)
    plant_registry.apply_parameters(controller_model, plant_cls, nominal)
    try:
        return controller_cls.from_config(controller_config, plant_cls.from_model(controller_model), control_period)
    except ValueError as err:
        fail("controller", str(err))


def _reference(cfg, context: BuildContext) -> Reference:
    """One trajectory per tracked output (default: constant zero), each built by its registered kind."""
    outputs = context.plant.output_names
    for key in cfg.reference:
        if key not in outputs:
            context.fail(f"reference.{key}", f"not a tracked output; expected one of: {', '.join(outputs)}")
    signals = []
    for output in outputs:
        spec = cfg.reference.get(output)
        if spec is None:
            signals.append(Constant())
        else:
            signals.append(REFERENCES.entry(spec.type).details["build"](spec, context, f"reference.{output}"))
    return Reference(signals)


def _disturbances(cfg, context: BuildContext) -> DisturbanceSet:
    """Every disturbance, built by its registered kind."""
    disturbances = []
    for i, spec in enumerate(cfg.disturbances):
        entry = DISTURBANCES.entry(spec.type)
        built = entry.details["build"](spec, context, f"disturbances[{i}]", i)
        if not isinstance(built, RUNTIME_KINDS):  # the engine applies these four only: refused, never ignored
            context.fail(f"disturbances[{i}]", f"the {spec.type!r} builder of {_origin(entry.module)} returned a "
                         f"{type(built).__name__}; expected one of the runtime disturbances of "
                         f"fuzzy_sm.sim.disturbances: {', '.join(k.__name__ for k in RUNTIME_KINDS)} "
                         "(docs/examples/README.md)")
        disturbances.append(built)
    names = [d.name for d in disturbances if not isinstance(d, AccelerationDisturbance)]
    if len(set(names)) != len(names):
        context.fail("disturbances", "two disturbances share a name")
    return DisturbanceSet(context.model, context.plant, disturbances, context.timestep)


def _origin(module: str) -> str:
    """Where a registered thing comes from, for a message: its plugin's file where it has one, else its module."""
    import sys

    found = getattr(sys.modules.get(module), "__file__", None)
    return f"the plugin {found}" if found and not module.startswith("fuzzy_sm.") else module


def _variations(cfg, context: BuildContext, plant_cls) -> ParameterSchedule | None:
    """Plant parameters that change during the run."""
    variations = []
    for i, spec in enumerate(cfg.variations):
        if spec.parameter not in plant_cls.parameters:
            context.fail(f"variations[{i}].parameter",
                         f"unknown plant parameter {spec.parameter!r}; expected one of: {', '.join(plant_cls.parameters)}")
        if plant_cls.parameters[spec.parameter].choices is not None:
            context.fail(f"variations[{i}].parameter", f"{spec.parameter!r} is a switch (one of "
                         f"{', '.join(f'{c:g}' for c in plant_cls.parameters[spec.parameter].choices)}), not a value "
                         "that varies during a run; set it in plant or controller.nominal")
        variations.append(ParameterVariation(spec.parameter, context.signal(spec.value, f"variations[{i}].value")))
    if len({v.name for v in variations}) != len(variations):
        context.fail("variations", "a parameter is varied twice")
    return ParameterSchedule(context.model, context.plant, variations, context.timestep) if variations else None


def _limits(cfg, plant: Plant, fail) -> list[tuple]:
    """State bounds that end a run."""
    limits = []
    for key, bound in cfg.limits.items():
        if key not in plant.state_names:
            fail(f"limits.{key}", f"not a state; expected one of: {', '.join(plant.state_names)}")
        reason = None
        if isinstance(bound, LimitConfig):
            bound, reason = bound.bound, bound.reason
        low, high = (-abs(bound), abs(bound)) if isinstance(bound, float) else bound
        if not high > low:
            fail(f"limits.{key}", "expected a positive bound or [low, high] with high > low")
        limits.append((plant.state_names.index(key), key, low, high, reason))
    return limits


def _outputs(cfg, plant: Plant, model, fail) -> tuple[dict[str, float], str | None]:
    """The settling bands of the metrics and the video's camera."""
    band = cfg.metrics.settling_band
    if isinstance(band, dict):
        for key in band:
            if key not in plant.output_names:
                fail(f"metrics.settling_band.{key}", f"not a tracked output; expected one of: {', '.join(plant.output_names)}")
        bands = {o: band.get(o, 0.01) for o in plant.output_names}
    else:
        bands = {o: band for o in plant.output_names}
    camera = cfg.outputs.video.camera
    if camera is not None and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
        cameras = [model.camera(c).name for c in range(model.ncam)]
        fail("outputs.video.camera", f"no camera {camera!r}; expected one of: {', '.join(cameras) or '(none)'}")
    if camera is None and model.ncam:
        camera = model.camera(0).name
    return bands, camera


def _claims(cfg, plant: Plant, fail) -> None:
    """The metric paths of the paper and expect blocks."""
    claims = [(f"paper.claims[{i}].metric", c.metric) for i, c in enumerate(cfg.paper.claims)] if cfg.paper else []
    claims += [(f"expect[{i}].metric", e.metric) for i, e in enumerate(cfg.expect)]
    for where, metric in claims:
        problem = _metric_path_problem(metric, plant)
        if problem:
            fail(where, problem)


def _check_run_size(sim: SimulationConfig, control_period: float, fail) -> None:
    """Refuse, before anything is built, a run over the ceilings of ``simulation`` (docs/reliability.md)."""
    substeps = control_period / sim.timestep
    if substeps > sim.max_substeps * (1 + 1e-9):
        fail("simulation.control_period",
             f"{substeps:.3g} physics steps per control period, over the ceiling simulation.max_substeps = "
             f"{sim.max_substeps}; lengthen simulation.timestep, shorten the control period, or raise max_substeps")
    steps = sim.duration / sim.timestep
    if steps > sim.max_steps * (1 + 1e-9):
        fail("simulation.duration",
             f"{steps:.3g} physics steps, over the ceiling simulation.max_steps = {sim.max_steps}; shorten "
             "simulation.duration, lengthen simulation.timestep, or raise simulation.max_steps")
    samples = sim.duration / control_period
    needed, available = samples * MEMORY_PER_SAMPLE, available_memory()
    if available is not None and needed > available:
        fail("simulation.duration",
             f"the run needs about {needed / 1e9:.3g} GB of memory for its outputs ({samples:.3g} samples), "
             f"and {available / 1e9:.3g} GB is available; shorten simulation.duration or lengthen the control period")


#: Memory a streamed run holds per logged sample while it writes its outputs: about 80 bytes measured
#: on cartpole_hfsmc (30 s against 300 s), with a margin for wider logs (docs/reliability.md).
MEMORY_PER_SAMPLE = 200


def _metric_path_problem(metric: str, plant: Plant) -> str | None:
    """Why ``metric`` is not a path into this plant's ``metrics.json`` (``None`` if it is)."""
    output_metrics = {name for name, _ in metrics_of("output")}
    control_metrics = {name for name, _ in metrics_of("control")}
    parts = metric.split(".")
    top = {"status", "diverged_at", "stopped_at", "simulated_time", "outputs", "control", "controller"}
    if parts[0] not in top:
        return f"expected a path into metrics.json starting with one of: {', '.join(sorted(top))}"
    if parts[0] == "outputs":
        if len(parts) != 3 or parts[1] not in plant.output_names or parts[2] not in output_metrics:
            return (f"expected outputs.<{'|'.join(plant.output_names)}>.<{'|'.join(sorted(output_metrics))}>")
    if parts[0] == "control":
        inputs = set(plant.input_names) if plant.n_inputs > 1 else set()
        ok = (len(parts) == 2 and parts[1] in control_metrics) or (
            len(parts) == 3 and parts[1] in inputs and parts[2] in control_metrics)
        if not ok:
            return f"expected control.<{'|'.join(sorted(control_metrics))}>" + (
                f" or control.<{'|'.join(plant.input_names)}>.<metric>" if inputs else "")
    if parts[0] == "controller" and len(parts) != 2:
        return "expected controller.<metric>"
    return None
