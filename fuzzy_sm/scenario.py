"""Scenario files: the schema, loading, and building the runtime objects of a run.

A scenario is one YAML file (see README, "Scenario format"). Loading it is two
steps, and both report problems the same way, as a :class:`ScenarioError` that
prints as one line ``FILE: FIELD: what was expected``:

1. :func:`load_scenario` parses the YAML and validates its structure with pydantic
   (types, ranges, unknown keys are errors);
2. :func:`build` compiles the MJCF model, builds the analytic plant, the
   controller, the reference and the disturbances, and checks everything that
   needs the model: parameter, body and camera names, the variables used in
   expressions, the length of the initial state.
"""

from __future__ import annotations

import copy
import math
import re
import zlib
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import mujoco
import numpy as np
import yaml
from pydantic import Discriminator, Field, Tag, ValidationError, field_validator, model_validator

from . import plants as plant_registry
from .control import CONTROLLERS, Controller
from .engine.loop import ClosedLoop
from .errors import InputError
from .files import available_memory
from .metrics import metrics_of
from .plants import ModelNotFoundError, ModelStructureError, Plant
from .schema import ExpressionText, NonNegativeNumber, Number, PositiveNumber, Strict, SweepConfig
from .sim.disturbances import (
    AccelerationDisturbance,
    BodyWrench,
    DisturbanceSet,
    JointTorque,
    Window,
    impulse,
)
from .sim.expressions import Expression, ExpressionError
from .sim.references import Constant, ExpressionTrajectory, Reference, Sine
from .sim.signals import ExpressionSignal, RandomSteps, WhiteNoise
from .sim.variations import ParameterSchedule, ParameterVariation


class ScenarioError(InputError):
    """A problem with a scenario file, printed as ``FILE: FIELD: message``."""

    def __init__(self, file: str | Path, field: str, message: str):
        self.file, self.field, self.message = str(file), field, message
        super().__init__(f"{self.file}: {field}: {message}" if field else f"{self.file}: {message}")


Vector3 = tuple[Number, Number, Number]
#: Default ceilings of ``simulation.max_steps`` and ``simulation.max_substeps``.
MAX_STEPS, MAX_SUBSTEPS = 10_000_000, 10_000
_NAME = re.compile(r"^[A-Za-z0-9_.-]+\Z")
#: The longest scenario name: it names a folder, and with its files' names must stay within the
#: file-name limit of common file systems (255 bytes).
_MAX_NAME = 100


def _shown(value, limit: int = 80, quote: bool = True) -> str:
    """A value as a message shows it: its repr (or the text itself), cut to ``limit`` characters."""
    text = repr(value) if quote else str(value)
    return text if len(text) <= limit else text[:limit] + f"... ({len(text)} characters)"


# --- schema ----------------------------------------------------------------
class PlantConfig(Strict):
    """``model``: a bundled model name or an MJCF path; every other key is a named plant parameter."""

    model_config = Strict.model_config | {"extra": "allow"}
    model: str

    @model_validator(mode="after")
    def _numeric_parameters(self):
        from .schema import _number

        for key, value in (self.model_extra or {}).items():
            try:
                self.model_extra[key] = _number(value)
            except ValueError as err:
                raise ValueError(f"{key}: {err}") from None
        return self

    @property
    def parameters(self) -> dict[str, float]:
        return dict(self.model_extra or {})


class SimulationConfig(Strict):
    duration: PositiveNumber
    timestep: PositiveNumber = 0.001
    control_period: PositiveNumber | None = None  # default: the time step
    integrator: Literal["Euler", "RK4", "implicit", "implicitfast"] = "RK4"
    #: Ceilings on the size of a run, checked before it starts (docs/reliability.md): physics
    #: steps in all (10^7: 10^4 s at 1 ms, hours of wall time) and per control period.
    #: They catch a typo such as ``timestep: 1.0e-12``; raise them for a run that really needs more.
    max_steps: Annotated[int, Field(gt=0)] = MAX_STEPS
    max_substeps: Annotated[int, Field(gt=0)] = MAX_SUBSTEPS


class VideoConfig(Strict):
    enabled: bool = True
    fps: Annotated[int, Field(gt=0, le=240)] = 30
    width: Annotated[int, Field(ge=16, le=3840)] = 640
    height: Annotated[int, Field(ge=16, le=2160)] = 360
    camera: str | None = None  # default: the model's first camera


class OutputsConfig(Strict):
    video: VideoConfig = Field(default_factory=VideoConfig)
    plot: bool = True
    csv: bool = True


class MetricsConfig(Strict):
    #: Band of the settling time (last time |e| exceeds it): one value, or one per output.
    settling_band: PositiveNumber | dict[str, PositiveNumber] = 0.01
    #: Bands of a sliding-mode controller's transition time (last time |S| exceeds it).
    transition_bands: Annotated[list[PositiveNumber], Field(min_length=1)] = [0.05, 0.01]
    #: Length of the final window of the "late" metrics (max |e|, max |S| over the last seconds).
    late_window: PositiveNumber = 10.0


class WindowFields(Strict):
    name: str | None = None
    window: tuple[NonNegativeNumber, Number] | None = None
    scale: Number = 1.0  # multiplies the disturbance: a single number to sweep its amplitude

    @field_validator("window")
    @classmethod
    def _ordered(cls, value):
        if value is not None and not value[1] > value[0]:
            raise ValueError("expected [start, end] with end > start")
        return value


class RandomStepsConfig(Strict):
    """Uniform on [low, high), held for ``period`` seconds (seed 002's ``rand`` signals)."""

    type: Literal["random_steps"]
    low: Number
    high: Number
    period: PositiveNumber

    @model_validator(mode="after")
    def _ordered(self):
        if not self.high > self.low:
            raise ValueError("expected high > low")
        return self


class RmsOf(Strict):
    """The RMS of a logged signal of another scenario's run (seed 004: "40 % of the input amplitude")."""

    scenario: str  # path, relative to this scenario file
    signal: str  # a column of its trajectory, e.g. tau1
    fraction: PositiveNumber = 1.0


class WhiteNoiseConfig(Strict):
    """Band-limited white noise: ``power`` (two-sided PSD, unit^2/Hz) and ``bandwidth`` (Hz), or
    ``std`` and ``sample_time`` (s), where ``std`` may be ``rms_of`` another run's signal."""

    type: Literal["white_noise"]
    power: PositiveNumber | None = None
    bandwidth: PositiveNumber | None = None
    std: NonNegativeNumber | None = None
    rms_of: RmsOf | None = None
    sample_time: PositiveNumber | None = None
    mean: Number = 0.0

    @model_validator(mode="after")
    def _one_parameterisation(self):
        by_power = self.power is not None and self.bandwidth is not None
        by_std = (self.std is not None) != (self.rms_of is not None) and self.sample_time is not None
        given = sum(v is not None for v in (self.power, self.bandwidth, self.std, self.rms_of, self.sample_time))
        if by_power == by_std or given != 2:
            raise ValueError("give either power and bandwidth, or sample_time and one of std, rms_of")
        return self


def _signal_kind(value):
    if isinstance(value, (str, int, float)) and not isinstance(value, bool):
        return "expression"
    return value.get("type") if isinstance(value, dict) else None


#: A signal: an expression of t and the state, or a random signal (chosen by its form,
#: so that an error is reported against the kind of signal that was meant).
SignalConfig = Annotated[
    Union[
        Annotated[ExpressionText, Tag("expression")],
        Annotated[RandomStepsConfig, Tag("random_steps")],
        Annotated[WhiteNoiseConfig, Tag("white_noise")],
    ],
    Discriminator(_signal_kind, custom_error_type="signal",
                  custom_error_message="expected an expression or a signal {type: random_steps | white_noise, ...}"),
]


class AccelerationConfig(WindowFields):
    """The papers' acceleration disturbances: ``d1: "1.5*x2**2"`` (signals of t, x1..xn)."""

    type: Literal["acceleration"]
    d: dict[str, SignalConfig]


class JointTorqueConfig(WindowFields):
    """A generalized force on named joints (N m on a hinge, N on a slide), realised as body wrenches."""

    type: Literal["joint_torque"]
    torque: dict[str, SignalConfig]


class VariationConfig(Strict):
    """A named plant parameter that changes during the run (seed 002's random masses)."""

    parameter: str
    value: SignalConfig


class BodyForceConfig(WindowFields):
    """A force and/or torque on a named body: a push."""

    type: Literal["body_force"]
    body: str
    force: Vector3 = (0.0, 0.0, 0.0)
    torque: Vector3 = (0.0, 0.0, 0.0)
    point: Vector3 | None = None  # in the body frame; default: the centre of mass
    frame: Literal["world", "body"] = "world"


class ImpulseConfig(Strict):
    """An impulse (N s) and/or angular impulse (N m s) on a body, spread over ``duration``."""

    type: Literal["impulse"]
    name: str | None = None
    scale: Number = 1.0
    body: str
    time: NonNegativeNumber
    impulse: Vector3 = (0.0, 0.0, 0.0)
    angular_impulse: Vector3 = (0.0, 0.0, 0.0)
    duration: PositiveNumber | None = None  # default: one physics step
    point: Vector3 | None = None
    frame: Literal["world", "body"] = "world"


DisturbanceConfig = Annotated[
    Union[AccelerationConfig, JointTorqueConfig, BodyForceConfig, ImpulseConfig], Field(discriminator="type")
]


class ConstantReference(Strict):
    type: Literal["constant"]
    value: Number = 0.0
    time: NonNegativeNumber = 0.0  # a step at this time ...
    initial: Number = 0.0  # ... from this value


class SineReference(Strict):
    type: Literal["sine"]
    amplitude: Number
    omega: Number = 1.0
    phase: Number = 0.0
    offset: Number = 0.0


class ExpressionReference(Strict):
    type: Literal["expression"]
    value: ExpressionText
    rate: ExpressionText
    acceleration: ExpressionText


ReferenceConfig = Annotated[
    Union[ConstantReference, SineReference, ExpressionReference], Field(discriminator="type")
]


class ClaimConfig(Strict):
    """A number the paper reports for this scenario's controller, and where it comes from.

    ``metric`` is a path into ``metrics.json`` (``outputs.x1.iae``, ``controller.transition_time``,
    ``control.tau1.isv``, ``status``). The paper's number times ``scale`` is in the
    metric's SI unit (Table 1 of seed 002 prints IAE x 10^-2: ``value: 2.80, scale: 0.01``).
    A claim is either a value (reproduced within ``tolerance``, relative, or
    ``abs_tolerance``), a bound (``at_most`` / ``at_least``) or a status (``equals: ok``).
    """

    metric: str
    label: str
    source: str  # "Table 1", "Fig. 8", "text, Section 4"
    value: Number | None = None
    at_most: Number | None = None
    at_least: Number | None = None
    equals: str | None = None
    scale: PositiveNumber = 1.0
    unit: str = ""
    tolerance: PositiveNumber = 0.25
    abs_tolerance: PositiveNumber | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        if sum(v is not None for v in (self.value, self.at_most, self.at_least, self.equals)) != 1:
            raise ValueError("a claim needs exactly one of value, at_most, at_least, equals")
        return self


class PaperSweepConfig(Strict):
    """A robustness sweep that tests one of the paper's claims, and where its results are published."""

    file: str  # the sweep file, relative to this scenario
    results: str  # its published results folder (``fuzzy-sm sweep FILE --out RESULTS``), relative to this scenario


class PaperConfig(Strict):
    """Which paper this scenario reproduces, and what that paper reports for it."""

    id: Annotated[str, Field(pattern=r"^\d{3}$")]  # the seed: "000" ... "004"
    title: str
    citation: str
    seed_file: str
    role: Literal["proposed", "comparison", "rival", "ablation"]  # the paper's controller, its rival, ours
    as_printed: bool = False  # the paper's own design exactly as printed (no correction)
    seeds: Annotated[int, Field(ge=1, le=10_000)] | None = None  # reproduce a stochastic scenario over this many seeds
    claims: list[ClaimConfig] = Field(default_factory=list)
    interpretations: list[str] = Field(default_factory=list)  # what the spec had to choose, for the report
    notes: list[str] = Field(default_factory=list)
    sweeps: list[PaperSweepConfig] = Field(default_factory=list)  # shown in the paper's report


class ExpectConfig(Strict):
    """Our own measured reference value of a metric, pinned by the regression tests."""

    metric: str
    value: Number | str | None
    tolerance: NonNegativeNumber = 0.0  # absolute
    rel_tolerance: NonNegativeNumber = 0.0


class LimitConfig(Strict):
    bound: Number | tuple[Number, Number]
    reason: str | None = None  # said when the limit ends a run, e.g. "fallen"


class Scenario(Strict):
    """The whole scenario file (README, "Scenario format")."""

    name: str
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    plant: PlantConfig
    controller: dict[str, Any]
    initial_state: list[Number]
    reference: dict[str, ReferenceConfig] = Field(default_factory=dict)
    disturbances: list[DisturbanceConfig] = Field(default_factory=list)
    #: Plant parameters that change during the run.
    variations: list[VariationConfig] = Field(default_factory=list)
    simulation: SimulationConfig
    #: State bounds that end a run as diverged: ``x1: 1.5708`` (|x1| <= 1.5708), ``x1: [low, high]``,
    #: or ``x1: {bound: ..., reason: "pole 1 fell"}``.
    limits: dict[str, Number | tuple[Number, Number] | LimitConfig] = Field(default_factory=dict)
    metrics: MetricsConfig = Field(default_factory=MetricsConfig)
    outputs: OutputsConfig = Field(default_factory=OutputsConfig)
    #: The paper this scenario reproduces (used by `fuzzy-sm reproduce`).
    paper: PaperConfig | None = None
    #: Our own reference values, checked by the regression tests.
    expect: list[ExpectConfig] = Field(default_factory=list)
    #: A robustness sweep of this scenario (`fuzzy-sm sweep`).
    sweep: SweepConfig | None = None

    @field_validator("name")
    @classmethod
    def _file_safe(cls, value):
        if not _NAME.match(value) or value in (".", ".."):
            raise ValueError("expected a plain file name: letters, digits, '_', '-' or '.' only, not '.' or '..' "
                             "(it names the output folder)")
        if len(value) > _MAX_NAME:
            raise ValueError(f"expected at most {_MAX_NAME} characters (it names the output folder), got {len(value)}")
        return value

    @field_validator("controller")
    @classmethod
    def _controller_type(cls, value):
        if "type" not in value:
            raise ValueError(f"type: required key is missing; expected one of: {', '.join(sorted(CONTROLLERS))}")
        kind = value["type"]
        if not isinstance(kind, str) or kind not in CONTROLLERS:  # a list or mapping is not even hashable
            raise ValueError(f"type: {CONTROLLERS.unknown(kind)}")
        return value


# --- loading -----------------------------------------------------------------
@dataclass
class LoadedScenario:
    config: Scenario
    path: Path
    text: str

    @property
    def name(self) -> str:
        return self.config.name


def _field(loc: tuple) -> str:
    """``disturbances[0].d.d1`` from pydantic's location, without the names pydantic gives
    the members of tagged unions (a field right after such a tag is kept: a reference's
    ``acceleration`` field follows the ``expression`` tag) and of plain unions
    (``function-before[_number(), float]``, ``list[...]``: every one has a bracket)."""
    parts: list[str] = []
    previous_was_tag = False
    for item in loc:
        if isinstance(item, int):
            parts.append(f"[{item}]")
            previous_was_tag = False
        elif "[" in item:
            continue
        elif item in _UNION_TAGS and not previous_was_tag:
            previous_was_tag = True
        else:  # a key typed with a newline or a control character is shown escaped: one line
            parts.append(("." if parts else "") + (item if item.isprintable() else repr(item)))
            previous_was_tag = False
    return "".join(parts)


_UNION_TAGS = {"acceleration", "joint_torque", "body_force", "impulse", "constant", "sine", "expression",
               "gaussian", "triangular", "sigmoid", "random_steps", "white_noise"}


def _message(error: dict) -> str:
    message = error["msg"]
    if error["type"] == "extra_forbidden":
        return "unknown key"
    if error["type"] == "missing":
        return "required key is missing"
    message = message.removeprefix("Value error, ")
    if error["type"] in ("float_parsing", "float_type", "int_parsing", "int_type") and "input" in error:
        message += f", got {_shown(error['input'])}"
    return message


def _validation_error(file, err: ValidationError, prefix: str = "") -> ScenarioError:
    first = err.errors()[0]
    field = _field(tuple(first["loc"]))
    if prefix:
        field = prefix + ("." + field if field and not field.startswith("[") else field)
    return ScenarioError(file, field, _message(first))


def _unprintable_key(tree, where: str = "") -> str | None:
    """The field of the first mapping key with a control character in it, if any.

    Keys become field names of one-line messages (plant parameters, channels, joints):
    a newline in one would split the line. Walked without recursion (YAML nests deep)
    and each node once (a YAML alias can make a node contain itself: ``a: &x [*x]``).
    """
    stack, seen = [(tree, where)], set()
    while stack:
        node, where = stack.pop()
        if id(node) in seen:
            continue
        seen.add(id(node))
        items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
        for key, value in items:
            if isinstance(key, str) and not key.isprintable():
                return (where + "." if where else "") + repr(key)
            stack.append((value, f"{where}[{key}]" if isinstance(key, int) and isinstance(node, list)
                          else (where + "." if where else "") + str(key)))
    return None


def load_scenario(path: str | Path, seed: int | None = None) -> LoadedScenario:
    """Read and validate a scenario file's structure (raises :class:`ScenarioError`)."""
    path = Path(path)
    try:
        found = path.is_file()
    except OSError as err:  # a name the file system cannot look up (too long): bad input, not a fault
        raise ScenarioError(path, "", f"cannot look up the file: {err.strerror or err}") from None
    if not found:
        raise ScenarioError(path, "", "file not found")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ScenarioError(path, "", f"not UTF-8 text (byte {err.start})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f"line {mark.line + 1}" if mark is not None else "yaml"
        reason = " ".join(str(getattr(err, "problem", None) or err).split())
        raise ScenarioError(path, where, f"not valid YAML ({reason})") from None
    except ValueError as err:  # PyYAML's own int(): more digits than Python converts (4300)
        raise ScenarioError(path, "yaml", f"not a usable value: {' '.join(str(err).split())[:120]}") from None
    except RecursionError:
        raise ScenarioError(path, "yaml", "nested too deeply") from None
    if not isinstance(data, dict):
        raise ScenarioError(path, "", "expected a YAML mapping of scenario keys at the top level")
    where = _unprintable_key(data)
    if where is not None:
        raise ScenarioError(path, where, "a key with an unprintable character (a newline, tab, NUL)")
    if seed is not None:
        data["seed"] = seed
    try:
        config = Scenario.model_validate(data)
    except ValidationError as err:
        raise _validation_error(path, err) from None
    return LoadedScenario(config, path, text)


# --- building a run ----------------------------------------------------------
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
                std = spec.std if spec.rms_of is None else reference_rms(file, spec.rms_of, f"{where}.rms_of")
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


# --- noise levels measured on another run ----------------------------------------
_RMS_CACHE: dict[tuple, float] = {}
_RMS_ACTIVE: set[Path] = set()


def reference_rms(file: Path, spec: "RmsOf", where: str) -> float:
    """``fraction * RMS`` of a logged signal over the whole run of another scenario.

    Seed 004 sizes its noise load as 40 % of the input amplitude of the undisturbed
    controller; the amplitude is measured here, never typed. Runs are cached per
    process (by file contents and signal).
    """
    try:
        path = (file.parent / spec.scenario).resolve()
        found = path.is_file()
    except (OSError, RuntimeError) as err:  # a name too long to look up, a symlink loop
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise ScenarioError(file, f"{where}.scenario", f"cannot look up {_shown(spec.scenario)}: {reason}") from None
    if not found:
        raise ScenarioError(file, f"{where}.scenario", f"file not found: {_shown(spec.scenario, quote=False)}")
    if path in _RMS_ACTIVE:
        raise ScenarioError(file, f"{where}.scenario", "a scenario cannot take its noise level from itself")
    key = (path, path.read_bytes(), spec.signal)
    if key not in _RMS_CACHE:
        _RMS_ACTIVE.add(path)
        try:
            result = build(load_scenario(path)).loop.run()
        finally:
            _RMS_ACTIVE.discard(path)
        if spec.signal not in result.log:
            raise ScenarioError(file, f"{where}.signal", f"{spec.scenario} logs no signal {spec.signal!r}")
        if result.diverged:
            raise ScenarioError(file, f"{where}.scenario", f"the reference run diverged: {result.message}")
        _RMS_CACHE[key] = float(np.sqrt(np.mean(np.square(result.log[spec.signal]))))
    return spec.fraction * _RMS_CACHE[key]
