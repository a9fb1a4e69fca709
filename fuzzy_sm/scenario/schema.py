"""The scenario file's schema: pydantic models of every block (docs/scenarios.md, "The scenario format")."""

from __future__ import annotations

import math
import re
from typing import Annotated, Any, ClassVar, Literal, Union

from pydantic import (BeforeValidator, Field, TypeAdapter, ValidationError, create_model, field_serializer,
                      field_validator, model_serializer, model_validator)

from ..control import CONTROLLERS
from ..registry import DISTURBANCES, REFERENCES, SIGNALS
from ..schema import FuzzySet, NonNegativeNumber, Number, PositiveNumber, Strict, SweepConfig, _number
from . import disturbances as _disturbances, references as _references  # noqa: F401 -- they register the built-in kinds
from .actuation import ActuatorsConfig
from .errors import _shown
from .sensors import SensorsConfig
from .signals import SignalConfig, signal_type, with_signals

#: Default ceilings of ``simulation.max_steps`` and ``simulation.max_substeps``.
MAX_STEPS, MAX_SUBSTEPS = 10_000_000, 10_000
_NAME = re.compile(r"^[A-Za-z0-9_.-]+\Z")
#: The longest scenario name: it names a folder, and with its files' names must stay within the
#: file-name limit of common file systems (255 bytes).
_MAX_NAME = 100


#: The packages whose models ``plant.model`` may name (``{dm_control: cartpole}``), with where they keep them.
MODEL_PACKAGES = ("dm_control", "gymnasium")


def _model_reference(value):
    """A bundled name or MJCF path (a string), or ``{package: name}`` naming one model of an installed
    package (docs/scenarios.md, "Models from installed packages"); the package is looked up when the
    scenario is built."""
    if isinstance(value, str):
        return value
    expected = f"a bundled model name, an MJCF path, or {{<{'|'.join(MODEL_PACKAGES)}>: <model name>}}"
    if not isinstance(value, dict):
        raise ValueError(f"expected {expected}, got {_shown(value)}")
    unknown = [key for key in value if key not in MODEL_PACKAGES]
    if unknown or len(value) != 1:
        what = f"unknown package {_shown(unknown[0])}" if unknown else f"{len(value)} packages"
        raise ValueError(f"{what}; expected exactly one of: {', '.join(MODEL_PACKAGES)} (a mapping {{package: model}})")
    (package, name), = value.items()
    if not isinstance(name, str) or not name:
        raise ValueError(f"{package}: expected the name of one of {package}'s models, got {_shown(name)}")
    return {package: name}


class PlantConfig(Strict):
    """``model``: a bundled model name, an MJCF path or ``{package: name}``; every other key is a named
    plant parameter."""

    model_config = Strict.model_config | {"extra": "allow"}
    model: Annotated[str | dict[str, str], BeforeValidator(_model_reference)]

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
    #: The picture (docs/performance.md, "The default video"): ``fast`` without multisampling and with
    #: x264's ``veryfast`` preset, about 0.4 of the first release's cost; ``fine`` the first release's picture.
    quality: Literal["fast", "fine"] = "fast"


_BOOLEAN = TypeAdapter(bool)
#: Rows a second of ``trajectory.csv`` by default (docs/outputs.md, "Outputs"): every 20th sample of a 1 kHz log.
DEFAULT_CSV_RATE = 50.0


def _csv_rate(value):
    """``"full"``, a positive finite rate in Hz (a number or a constant expression), or ``None`` (the default)."""
    if value is None or value == "full":
        return value
    try:
        rate = _number(value)
    except ValueError:
        rate = None
    if rate is None or not rate > 0:
        raise ValueError(f"expected full (every sample) or a positive rate in Hz, got {_shown(value)}")
    return rate


class CsvConfig(Strict):
    """``outputs.csv``: the rate of ``trajectory.csv``'s rows (docs/outputs.md, "Outputs").

    ``rate: full`` writes every logged sample; a number of Hz must be the log's rate
    (``1 / control_period``) divided by a whole number, so that every row is a logged
    sample; no rate (``csv: true``) is the default, :data:`DEFAULT_CSV_RATE` or as near as
    the log allows.
    """

    rate: Annotated[Any, BeforeValidator(_csv_rate)] = None

    def every(self, control_period: float) -> int:
        """Write every ``k``-th logged sample; raises ``ValueError`` when ``rate`` is not the log's rate over ``k``.

        The default keeps the largest ``k`` whose rate is at least :data:`DEFAULT_CSV_RATE`
        (every sample when the log is slower).
        """
        log_rate = 1.0 / control_period
        if self.rate == "full":
            return 1
        if self.rate is None:
            return max(1, math.floor(log_rate / DEFAULT_CSV_RATE * (1 + 1e-9)))
        ratio = log_rate / self.rate  # infinite for a rate of 1e-320 Hz
        k = round(ratio) if math.isfinite(ratio) else 0
        if k < 1 or not math.isclose(k * self.rate, log_rate, rel_tol=1e-9):
            rates = ", ".join(f"{log_rate / j:.6g}" for j in (1, 2, 4, 5, 10, 20, 50, 100))
            raise ValueError(f"expected full or the log's rate ({log_rate:.6g} Hz, 1/simulation.control_period) over "
                             f"a whole number, so that every row is a logged sample ({rates}, ...), got {self.rate:g}")
        return k


class OutputsConfig(Strict):
    video: VideoConfig = Field(default_factory=VideoConfig)
    plot: bool = True
    #: ``true`` (the default rate), ``false`` (no ``trajectory.csv``) or ``{rate: <Hz> | full}``.
    csv: CsvConfig | None = Field(default_factory=CsvConfig)

    @field_validator("csv", mode="before")
    @classmethod
    def _csv_switch(cls, value):
        if isinstance(value, (dict, CsvConfig)):
            return value
        try:  # what every other switch of the file accepts as a boolean (true, false, yes, no, 1, 0)
            return {} if _BOOLEAN.validate_python(value) else None
        except ValidationError:
            raise ValueError(f"expected true, false or {{rate: <Hz> | full}}, got {_shown(value)}") from None

    @field_serializer("csv")
    def _csv_as_written(self, csv: CsvConfig | None):
        """``true`` or ``false`` when no rate is given: such a scenario dumps as it did before
        ``outputs.csv.rate`` existed, so that published sweeps keep their fingerprints."""
        if csv is None or csv.rate is None:
            return csv is not None
        return {"rate": csv.rate}


class MetricsConfig(Strict):
    #: Band of the settling time (last time |e| exceeds it): one value, or one per output.
    settling_band: PositiveNumber | dict[str, PositiveNumber] = 0.01
    #: Bands of a sliding-mode controller's transition time (last time |S| exceeds it).
    transition_bands: Annotated[list[PositiveNumber], Field(min_length=1)] = [0.05, 0.01]
    #: Length of the final window of the "late" metrics (max |e|, max |S| over the last seconds).
    late_window: PositiveNumber = 10.0
    #: Hz: ``control.high_frequency_fraction`` is the fraction of the control's spectral power above it
    #: (docs/metrics.md §3): above the closed-loop bandwidth of every bundled system (a few Hz), below
    #: the Nyquist frequency of a log at 100 Hz (the standard models' control period, 0.01 s).
    chatter_frequency: PositiveNumber = 20.0


class ClaimConfig(Strict):
    """A number the paper reports for this scenario's controller, and where it comes from.

    ``metric`` is a path into ``metrics.json`` (``outputs.x1.iae``, ``controller.transition_time``,
    ``control.tau1.isv``, ``status``). The paper's number times ``scale`` is in the
    metric's SI unit (Table 1 of paper 002 prints IAE x 10^-2: ``value: 2.80, scale: 0.01``).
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

    id: Annotated[str, Field(pattern=r"^\d{3}$")]  # the paper's number: "000" ... "004" (docs/reproduction/)
    title: str
    citation: str  # authors, venue, year (and DOI where known), as the reproduction page prints it under the title
    #: Deprecated and ignored: older scenario files named a text file that was never part of the project.
    #: Accepted so that they still load; the paper is cited by ``title`` and ``citation``.
    seed_file: str | None = None
    role: Literal["proposed", "comparison", "rival", "ablation"]  # the paper's controller, its rival, ours
    as_printed: bool = False  # the paper's own design exactly as printed (no correction)
    #: The system the scenario runs the paper on, where a paper is checked on more than one (paper 004:
    #: its own continuum robot, and the two-link arm as a ``secondary`` check); each gets its own verdict.
    system: str | None = None
    secondary: bool = False
    seeds: Annotated[int, Field(ge=1, le=10_000)] | None = None  # reproduce a stochastic scenario over this many seeds
    claims: list[ClaimConfig] = Field(default_factory=list)
    interpretations: list[str] = Field(default_factory=list)  # what the reconstruction had to choose, for the report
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


class VariationConfig(Strict):
    """A named plant parameter that changes during the run (paper 002's random masses)."""

    signal_fields: ClassVar[tuple[str, ...]] = ("value",)
    parameter: str
    value: SignalConfig



class ScenarioFields(Strict):
    """The whole scenario file (docs/scenarios.md, "The scenario format"); :func:`scenario_model` types its
    ``reference``, ``disturbances`` and ``variations`` by the registered kinds."""

    name: str
    description: str = ""
    seed: Annotated[int, Field(ge=0)] = 0
    plant: PlantConfig
    controller: dict[str, Any]
    initial_state: list[Number]
    #: ``reference``, ``disturbances`` and ``variations`` are typed by :func:`scenario_model`.
    reference: dict[str, Any] = Field(default_factory=dict)
    disturbances: list[Any] = Field(default_factory=list)
    #: Plant parameters that change during the run.
    variations: list[Any] = Field(default_factory=list)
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
    #: What the controller sees (docs/bench.md): measurement noise, quantisation, delay, jitter.
    sensors: SensorsConfig | None = None
    #: What reaches the plant: saturation, rate limit, lag, dead zone (docs/bench.md, "Actuators").
    actuators: ActuatorsConfig | None = None

    #: Sections left out of the dump when absent, so that a scenario without them dumps (and
    #: fingerprints its sweeps) as it did before they existed.
    _OMITTED_WHEN_ABSENT: ClassVar[tuple[str, ...]] = ("sensors", "actuators")

    @model_serializer(mode="wrap")
    def _without_absent_sections(self, handler):
        data = handler(self)
        for key in self._OMITTED_WHEN_ABSENT:
            if isinstance(data, dict) and data.get(key, ...) is None:
                del data[key]
        return data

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


def _versions() -> tuple[int, int, int]:
    return DISTURBANCES.version, REFERENCES.version, SIGNALS.version


_MODELS: dict[tuple[int, int, int], type[ScenarioFields]] = {}


def _kinds(registry, signal) -> Any:
    """The union of a registry's config classes, told apart by ``type``."""
    members = tuple(with_signals(entry.value, signal) for entry in registry.entries())
    return Annotated[Union[members], Field(discriminator="type")] if len(members) > 1 else members[0]


def scenario_model() -> type[ScenarioFields]:
    """The :class:`Scenario` model of the kinds registered now (rebuilt when a registry changes)."""
    key = _versions()
    if key not in _MODELS:
        signal = signal_type() if SIGNALS.version != _BUILT_IN[2] else SignalConfig
        _MODELS.clear()
        _MODELS[key] = create_model(
            "Scenario", __base__=ScenarioFields, __module__=__name__, __doc__=ScenarioFields.__doc__,
            reference=(dict[str, _kinds(REFERENCES, signal)], Field(default_factory=dict)),
            disturbances=(list[_kinds(DISTURBANCES, signal)], Field(default_factory=list)),
            variations=(list[with_signals(VariationConfig, signal)], Field(default_factory=list)),
        )
    return _MODELS[key]


def validate_scenario(data: Any) -> ScenarioFields:
    """A scenario's mapping validated against the kinds registered now (raises pydantic's ``ValidationError``)."""
    return scenario_model().model_validate(data)


def union_tags() -> set[str]:
    """The names pydantic gives the members of the schema's tagged unions (left out of error fields)."""
    fuzzy = {member.model_fields["type"].annotation.__args__[0] for member in FuzzySet.__origin__.__args__}
    return {"expression", *DISTURBANCES, *REFERENCES, *SIGNALS, *fuzzy}


_BUILT_IN = _versions()


def __getattr__(name: str):
    if name == "Scenario":  # the model of the kinds registered now
        return scenario_model()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
