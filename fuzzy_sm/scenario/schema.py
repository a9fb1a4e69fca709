"""The scenario file's schema: pydantic models of every block (README, "Scenario format")."""

from __future__ import annotations

import re
from typing import Annotated, Any, Literal, Union

from pydantic import Discriminator, Field, Tag, field_validator, model_validator

from ..control import CONTROLLERS
from ..schema import ExpressionText, NonNegativeNumber, Number, PositiveNumber, Strict, SweepConfig

Vector3 = tuple[Number, Number, Number]
#: Default ceilings of ``simulation.max_steps`` and ``simulation.max_substeps``.
MAX_STEPS, MAX_SUBSTEPS = 10_000_000, 10_000
_NAME = re.compile(r"^[A-Za-z0-9_.-]+\Z")
#: The longest scenario name: it names a folder, and with its files' names must stay within the
#: file-name limit of common file systems (255 bytes).
_MAX_NAME = 100


class PlantConfig(Strict):
    """``model``: a bundled model name or an MJCF path; every other key is a named plant parameter."""

    model_config = Strict.model_config | {"extra": "allow"}
    model: str

    @model_validator(mode="after")
    def _numeric_parameters(self):
        from ..schema import _number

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

