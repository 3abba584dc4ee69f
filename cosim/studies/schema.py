"""The sweep and tune files as typed models: validated whole before any run, and their JSON Schema.

The semantics (which runs a sweep makes, how a trial is scored) live in :mod:`cosim.studies.sweep`
and :mod:`cosim.studies.tune`; these models say what a file may contain, so that a misspelt key,
a value of the wrong type or a file of another kind is refused with the key that is wrong.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from ..scenario import KeyedError, Strict, register_union_tags, validate_model

__all__ = ["SweepFile", "TuneFile", "CycleFile", "parse_sweep_file", "parse_tune_file", "parse_cycle_file",
           "json_schema"]  # fmt: skip

Number = Annotated[float, Field(allow_inf_nan=False)]
Range = Annotated[list[Number], Field(min_length=2, max_length=2)]


class VaryDist(Strict):
    """A Monte-Carlo distribution of one key: exactly one of ``uniform``, ``scale_uniform``, ``same_as``."""

    uniform: Range | None = Field(None, description="[low, high]: the value drawn uniformly in it")
    scale_uniform: Range | None = Field(None, description="[low, high]: the base value times a factor drawn in it")
    same_as: str | None = Field(None, description="the value drawn for another varied key (listed before this one)")

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("uniform", "scale_uniform", "same_as") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("expected exactly one of uniform: [low, high], scale_uniform: [low, high], same_as: KEY")
        for k in ("uniform", "scale_uniform"):
            r = getattr(self, k)
            if r is not None and not r[0] <= r[1]:
                raise KeyedError(k, f"expected [low, high] with low <= high, got {r}")
        return self


class MonteCarlo(Strict):
    """Random draws crossed with the variants and the grid."""

    draws: Annotated[int, Field(ge=1, le=100_000)] = Field(1, description="draws per variant and grid point")
    seed: Annotated[int, Field(ge=0)] = Field(0, description="draw d uses the generator seeded with [seed, d]")
    vary: dict[str, VaryDist] = Field(
        {}, description="dotted scenario key: its distribution; the keys draw in the order listed, from one "
        "random stream per draw, so listing them in another order draws other plants (from the same distribution)"
    )


class Pivot(Strict):
    """A two-way table of one column of the sweep table (such as the paper's Table 2), with a heat map."""

    index: str = Field(description="swept key of the rows")
    columns: str = Field(description="swept key of the columns")
    value: str = Field(description="a column of the sweep table, e.g. abs_error_mean_m")
    scale: Annotated[float, Field(gt=0, allow_inf_nan=False)] = Field(1.0, description="factor applied to value")
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.\-]+$")] = Field("pivot", description="file name stem")


class Evaluation(Strict):
    """The runs of a sweep: variants x grid points x Monte-Carlo draws."""

    variants: dict[str, dict[str, Any] | None] = Field(
        {}, description="NAME: {overrides}; a variant may name its own base scenario"
    )
    grid: dict[str, Any] = Field(
        {}, description="dotted key: [values]; every combination is a run. controller.amplifiers also takes "
        "partitions (every wiring of the plant's motors: 15 for four) or {partitions: M} (those with M amplifiers, "
        "a count or a list of counts)"
    )
    where: str | None = Field(
        None, description="keep only grid points where this holds, e.g. 'controller.mpc.Ns <= controller.mpc.N'"
    )
    montecarlo: MonteCarlo | None = None

    @model_validator(mode="after")
    def _grid(self):
        for key, v in self.grid.items():
            if isinstance(v, list) and v:
                continue
            if key == "controller.amplifiers":
                counts = v.get("partitions") if isinstance(v, dict) and set(v) == {"partitions"} else None
                if v == "partitions" or _counts(counts):
                    continue
                raise KeyedError(f"grid.{key}", f"expected [values...], partitions or {{partitions: M}} (M a "
                                 f"number of amplifiers or a list of them), got {v!r}")  # fmt: skip
            raise KeyedError(f"grid.{key}", f"expected a non-empty list of values, got {v!r}")
        return self


def _counts(c) -> bool:
    def one(m) -> bool:
        return isinstance(m, int) and not isinstance(m, bool) and m >= 1

    return one(c) or (isinstance(c, list) and bool(c) and all(one(m) for m in c))


class SweepFile(Evaluation):
    """A sweep file (``cosim sweep``)."""

    base: str | None = Field(None, description="the scenario file, relative to this file")
    set: dict[str, Any] = Field({}, description="overrides applied to every run (dotted keys or nested)")
    pivot: Pivot | None = None
    workers: Annotated[int, Field(ge=1, le=1024)] | None = Field(None, description="default worker processes")

    @model_validator(mode="after")
    def _base(self):
        if self.base is None and not (self.variants and all((v or {}).get("base") for v in self.variants.values())):
            raise KeyedError("base", "required key is missing (or give every variant its own base)")
        return self


class SearchDist(Strict):
    """The distribution of one searched key: exactly one of ``uniform``, ``log_uniform``, ``int``, ``choice``."""

    uniform: Range | None = None
    log_uniform: Range | None = None
    int: Range | None = None
    choice: Annotated[list[Any], Field(min_length=1)] | Literal["partitions"] | dict[str, Any] | None = Field(
        None, description="[values...]; for controller.amplifiers also partitions or {partitions: M}: the plant's "
        "wirings"
    )

    @model_validator(mode="after")
    def _one(self):
        given = [k for k in ("uniform", "log_uniform", "int", "choice") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                "expected exactly one of {uniform: [low, high]}, {log_uniform: [low, high]}, {int: [low, high]}, "
                "{choice: [values...]}"
            )
        c = self.choice
        if isinstance(c, dict) and not (set(c) == {"partitions"} and _counts(c["partitions"])):
            raise KeyedError("choice", f"expected [values...], partitions or {{partitions: M}}, got {c!r}")
        return self


class MetricObjective(Strict):
    """Minimise one summary metric (or spec value), reduced over the evaluation runs."""

    metric: str = Field(
        description="a summary metric, a spec's name (its value), or worst_margin (each run's largest value / limit)"
    )
    reduce: Literal["mean", "max"] = "mean"


class TuneFile(Strict):
    """A tune file (``cosim tune``)."""

    base: str = Field(description="the scenario file, relative to this file")
    set: dict[str, Any] = Field({}, description="overrides applied to every run of every trial")
    evaluate: Evaluation = Field(Evaluation(), description="the runs each trial is scored on (sweep syntax)")
    space: Annotated[dict[str, SearchDist], Field(min_length=1)] = Field(description="dotted key: its distribution")
    objective: Literal["worst_margin"] | MetricObjective = Field(
        "worst_margin", description="worst_margin: the largest value / limit over runs and specs (< 1: all pass)"
    )
    sampler: Literal["tpe", "random", "cmaes"] = "tpe"
    seed: Annotated[int, Field(ge=0)] = 0


register_union_tags("MetricObjective", "literal['worst_margin']", "str", "dict[str,any]", "list[any]")


class CycleCases(Strict):
    """The cases every scale is judged on: encoder zero offsets times payloads."""

    offsets: Annotated[int, Field(ge=1, le=1000)] = Field(
        8, description="sets of encoder zero offsets, each encoder's drawn independently and uniformly over its code"
    )
    payloads: Annotated[list[Annotated[float, Field(ge=0, allow_inf_nan=False)]], Field(min_length=1)] = Field(
        [0.0, 0.3], description="plant.parameters.M_L of the cases [kg]"
    )
    seed: Annotated[int, Field(ge=0)] = Field(0, description="offset set d uses the generator seeded with [seed, d]")


class CycleScales(Strict):
    """The range of trajectory.time_scale searched, and how finely."""

    slowest: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)] = Field(1.0, description="the slow end")
    fastest: Annotated[float, Field(gt=0, le=100, allow_inf_nan=False)] = Field(0.5, description="the fast end")
    coarse: Annotated[int, Field(ge=2, le=100)] = Field(
        6, description="scales of the coarse grid, slowest to fastest, before the bisection"
    )
    tolerance: Annotated[float, Field(gt=0, lt=1)] = Field(
        0.05, description="the bisection stops when the bracket is within this fraction of the shortest scale held"
    )

    @model_validator(mode="after")
    def _order(self):
        if not self.fastest < self.slowest:
            raise KeyedError("fastest", f"{self.fastest:g} must be below slowest = {self.slowest:g}")
        return self


class CycleAmplifier(Strict):
    """The amplifier the table rates and prices: its currents come from the commands, its savings from the count."""

    a_per_v: Annotated[float, Field(gt=0, le=1e4, allow_inf_nan=False)] = Field(
        1.0, description="output current per volt of command [A/V] (a current-mode amplifier: a motor's torque "
        "constant is its torque per volt K over this)"
    )
    price: Annotated[float, Field(ge=0, allow_inf_nan=False)] | None = Field(
        None, description="the price of one amplifier, any currency: the table states what each wiring saves"
    )


class CycleFile(Strict):
    """A shortest-cycle study (``cosim cycle``): per variant and wiring, the shortest time_scale from which every
    slower one holds every spec on every case."""

    base: str = Field(description="the scenario file (a segments trajectory), relative to this file")
    set: dict[str, Any] = Field({}, description="overrides applied to every run (dotted keys or nested)")
    variants: dict[str, dict[str, Any] | None] = Field(
        {}, description="NAME: {overrides}; a variant may name its own base scenario (the controllers compared)"
    )
    wirings: Any = Field(
        "partitions", description="controller.amplifiers of the runs: a list of wirings, partitions (every wiring of "
        "the plant's motors) or {partitions: M}"
    )
    cases: CycleCases = Field(CycleCases(), description="what every scale is judged on")
    scales: CycleScales = Field(CycleScales(), description="the range searched")
    amplifier: CycleAmplifier = Field(CycleAmplifier(), description="the amplifier's current scaling and price")
    workers: Annotated[int, Field(ge=1, le=1024)] | None = Field(None, description="default worker processes")

    @model_validator(mode="after")
    def _wirings(self):
        w = self.wirings
        ok = w == "partitions" or (isinstance(w, dict) and set(w) == {"partitions"} and _counts(w["partitions"]))
        ok = ok or (isinstance(w, list) and bool(w) and all(isinstance(x, list) and x for x in w))
        if not ok:
            raise KeyedError("wirings", f"expected a list of wirings ([[[1, 2], [3, 4]], ...]), partitions or "
                             f"{{partitions: M}}, got {w!r}")  # fmt: skip
        return self


def parse_cycle_file(data: Any, file: str) -> CycleFile:
    return validate_model(CycleFile, data, file, "cycle")


def parse_sweep_file(data: Any, file: str) -> SweepFile:
    return validate_model(SweepFile, data, file, "sweep")


def parse_tune_file(data: Any, file: str) -> TuneFile:
    return validate_model(TuneFile, data, file, "tune")


def json_schema(kind: str) -> dict:
    """The JSON Schema of a ``scenario``, ``sweep``, ``tune`` or ``cycle`` file."""
    from ..scenario import Scenario

    model = {"scenario": Scenario, "sweep": SweepFile, "tune": TuneFile, "cycle": CycleFile}[kind]
    return model.model_json_schema()
