"""Building a run from a validated scenario: the model, the plant, the controller, the reference,
the disturbances, the variations, the limits and the outputs (raises :class:`ScenarioError`)."""

from __future__ import annotations

import copy
import math
import zlib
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
from ..plants import ModelNotFoundError, ModelStructureError, Plant
from ..sim.disturbances import (
    AccelerationDisturbance,
    BodyWrench,
    DisturbanceSet,
    JointTorque,
    Window,
    impulse,
)
from ..sim.expressions import Expression, ExpressionError
from ..sim.references import Constant, ExpressionTrajectory, Reference, Sine
from ..sim.signals import ExpressionSignal, RandomSteps, WhiteNoise
from ..sim.variations import ParameterSchedule, ParameterVariation
from .errors import ScenarioError
from .loading import LoadedScenario, _validation_error
from .schema import (
    AccelerationConfig,
    BodyForceConfig,
    ConstantReference,
    JointTorqueConfig,
    LimitConfig,
    RandomStepsConfig,
    RmsOf,
    Scenario,
    SimulationConfig,
    SineReference,
    WhiteNoiseConfig,
)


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


def build(loaded: LoadedScenario) -> Setup:
    """Turn a validated scenario into a ready :class:`~fuzzy_sm.engine.loop.ClosedLoop` (raises :class:`ScenarioError`)."""
    from . import noise_levels as _noise_levels

    cfg, file = loaded.config, loaded.path

    def fail(field: str, message: str):
        raise ScenarioError(file, field, message)

    # plant and model
    try:
        model_path = plant_registry.locate_model(cfg.plant.model, file.parent)
    except ModelNotFoundError as err:
        fail("plant.model", str(err))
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
        if plant_cls.parameters[name].positive and not value > 0:
            fail(f"plant.{name}", f"expected a positive number, got {value}")
    plant_registry.apply_parameters(model, plant_cls, cfg.plant.parameters)
    try:
        plant = plant_cls.from_model(model)
    except ModelStructureError as err:
        fail("plant.model", f"{model_path.name} does not realise the analytic {plant_cls.model_name}: {err}")

    sim = cfg.simulation
    control_period = sim.control_period or sim.timestep
    _check_run_size(sim, control_period, fail)
    model.opt.timestep = sim.timestep
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{sim.integrator.upper()}")
    ratio = control_period / sim.timestep
    if abs(ratio - round(ratio)) > 1e-9 * ratio or round(ratio) < 1:
        fail("simulation.control_period", f"expected a whole multiple of the time step {sim.timestep}")

    # controller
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
        if plant_cls.parameters[name].positive and not value > 0:
            fail(f"controller.nominal.{name}", f"expected a positive number, got {value}")
    controller_model = copy.deepcopy(model)
    plant_registry.apply_parameters(controller_model, plant_cls, nominal)
    try:
        controller = controller_cls.from_config(controller_config, plant_cls.from_model(controller_model), control_period)
    except ValueError as err:
        fail("controller", str(err))

    # initial state and reference
    if len(cfg.initial_state) != plant.n_states:
        fail("initial_state", f"expected {plant.n_states} values ({', '.join(plant.state_names)}), got {len(cfg.initial_state)}")
    signals = []
    for key in cfg.reference:
        if key not in plant.output_names:
            fail(f"reference.{key}", f"not a tracked output; expected one of: {', '.join(plant.output_names)}")
    for output in plant.output_names:
        spec = cfg.reference.get(output)
        if spec is None:
            signals.append(Constant())
        elif isinstance(spec, ConstantReference):
            signals.append(Constant(spec.value, spec.time, spec.initial))
        elif isinstance(spec, SineReference):
            signals.append(Sine(spec.amplitude, spec.omega, spec.phase, spec.offset))
        else:
            exprs = {}
            for part in ("value", "rate", "acceleration"):
                try:
                    exprs[part] = Expression(getattr(spec, part), ("t",))
                except ExpressionError as err:
                    fail(f"reference.{output}.{part}", str(err))
            signals.append(ExpressionTrajectory(**exprs))
    reference = Reference(signals)

    # disturbances
    variables = ("t",) + plant.state_names

    random_signals = []

    def signal(spec, where: str):
        """A signal from its configuration; random ones get a generator keyed by their place in the file."""
        seed = np.random.SeedSequence(cfg.seed, spawn_key=(zlib.crc32(where.encode()),))
        try:
            if isinstance(spec, str):
                return ExpressionSignal(Expression(spec, variables))
            random_signals.append(where)
            if isinstance(spec, RandomStepsConfig):
                built = RandomSteps(seed, spec.low, spec.high, spec.period)
            elif spec.power is not None:
                built = WhiteNoise.from_power(seed, spec.power, spec.bandwidth, spec.mean)
            else:
                std = spec.std if spec.rms_of is None else _noise_levels.reference_rms(file, spec.rms_of, f"{where}.rms_of")
                built = WhiteNoise(seed, std, spec.sample_time, spec.mean)
            built.prepare(sim.timestep)
            return built
        except ScenarioError:
            raise  # from a referenced scenario: already one line with its own file and field
        except (ExpressionError, ValueError) as err:
            fail(where, str(err))

    disturbances = []
    for i, spec in enumerate(cfg.disturbances):
        where = f"disturbances[{i}]"
        window = Window(*spec.window) if getattr(spec, "window", None) else Window()
        if isinstance(spec, AccelerationConfig):
            channels = {}
            for key, text in spec.d.items():
                if key not in plant.disturbance_names:
                    fail(f"{where}.d.{key}", f"unknown channel; expected one of: {', '.join(plant.disturbance_names)}")
                channels[plant.disturbance_names.index(key)] = signal(text, f"{where}.d.{key}")
            disturbances.append(AccelerationDisturbance(channels, window, spec.name or "d", spec.scale))
            continue
        if isinstance(spec, JointTorqueConfig):
            channels, names = {}, {}
            for joint, text in spec.torque.items():
                index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
                if index < 0:
                    joints = [model.joint(j).name for j in range(model.njnt)]
                    fail(f"{where}.torque.{joint}", f"no joint {joint!r}; expected one of: {', '.join(joints)}")
                dof = int(model.jnt_dofadr[index])
                channels[dof], names[dof] = signal(text, f"{where}.torque.{joint}"), joint
            disturbances.append(JointTorque(channels, names, window, spec.name or f"torque{i + 1}", spec.scale))
            continue
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, spec.body)
        if body <= 0:
            names = [model.body(b).name for b in range(1, model.nbody)]
            fail(f"{where}.body", f"no body {spec.body!r} in the model; expected one of: {', '.join(names)}")
        point = None if spec.point is None else np.array(spec.point)
        if isinstance(spec, BodyForceConfig):
            disturbances.append(BodyWrench(body, np.array(spec.force), np.array(spec.torque), point, spec.frame,
                                           window, spec.name or f"push{i + 1}", spec.scale))
        else:
            kick = impulse(body, np.array(spec.impulse), np.array(spec.angular_impulse), spec.time,
                           spec.duration or sim.timestep, sim.timestep, point, spec.frame, spec.name or f"impulse{i + 1}")
            kick.scale = spec.scale
            disturbances.append(kick)
    names = [d.name for d in disturbances if not isinstance(d, AccelerationDisturbance)]
    if len(set(names)) != len(names):
        fail("disturbances", "two disturbances share a name")
    disturbance_set = DisturbanceSet(model, plant, disturbances, sim.timestep)

    # time-varying parameters
    variations = []
    for i, spec in enumerate(cfg.variations):
        if spec.parameter not in plant_cls.parameters:
            fail(f"variations[{i}].parameter",
                 f"unknown plant parameter {spec.parameter!r}; expected one of: {', '.join(plant_cls.parameters)}")
        variations.append(ParameterVariation(spec.parameter, signal(spec.value, f"variations[{i}].value")))
    if len({v.name for v in variations}) != len(variations):
        fail("variations", "a parameter is varied twice")
    schedule = ParameterSchedule(model, plant, variations, sim.timestep) if variations else None

    # limits that end a run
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

    # metrics and outputs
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

    loop = ClosedLoop(model, plant, controller, reference, disturbance_set, np.array(cfg.initial_state),
                      sim.duration, control_period, limits, schedule)
    if not math.isclose(loop.n_control * loop.control_period, sim.duration, rel_tol=1e-9):
        fail("simulation.duration", f"expected a whole number of control periods ({loop.control_period} s)")
    # metric paths of the paper and expect blocks
    claims = [(f"paper.claims[{i}].metric", c.metric) for i, c in enumerate(cfg.paper.claims)] if cfg.paper else []
    claims += [(f"expect[{i}].metric", e.metric) for i, e in enumerate(cfg.expect)]
    for where, metric in claims:
        problem = _metric_path_problem(metric, plant)
        if problem:
            fail(where, problem)

    dependencies = (model_path, *(file.parent / r.scenario for r in _rms_references(cfg)))
    return Setup(loaded, model, model_path, plant, controller, loop, bands, camera, bool(random_signals),
                 tuple(Path(d).resolve() for d in dependencies))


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


def _rms_references(cfg: Scenario) -> list["RmsOf"]:
    """Every ``rms_of`` of the scenario: the runs whose results size its noise."""
    found = []
    channels = [d.d if isinstance(d, AccelerationConfig) else d.torque for d in cfg.disturbances
                if isinstance(d, (AccelerationConfig, JointTorqueConfig))]
    specs = [spec for group in channels for spec in group.values()] + [v.value for v in cfg.variations]
    for spec in specs:
        if isinstance(spec, WhiteNoiseConfig) and spec.rms_of is not None:
            found.append(spec.rms_of)
    return found

