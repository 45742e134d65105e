"""The run plan of the report: every preset, and the thesis's variations of them; running it."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any, Sequence

from ...results import OUTPUT_KEYS, SimulationResult
from ...runs import INVALID, RunOutcome, one_line, run_one
from .text import clean, g, num, value_text

S1, S2, S2_K2, S3_03, S3_04 = "s1", "s2", "s2-k2-0.6", "s3-eta-0.3", "s3-eta-0.4"
S4, S5, S6 = "s4-deformation-control", "s5-speed-control", "s6-quality-control"
ETAS = (0.2, 0.3, 0.4)
#: Table 5.1 open loop: eta -> preset.
OPEN_LOOP = {0.2: S2, 0.3: S3_03, 0.4: S3_04}
#: Friction study (thesis 5.1.6, Figs. 5.19-5.24) on S4: the last run before the speed controller.
FRICTION_BASE = S4
ALPHAS = (0.05, 0.1)
MUS = (0.2, 0.4, 0.6)
#: Quality-loop gains of Fig. 5.30, in the thesis's (cm/s)/(mL/cm) (key control.quality.kp).
QUALITY_GAINS = (25.0, 50.0, 100.0, 200.0)
#: Table 5.2 "control (-)": S6 with the quality loop switched off (everything else S6's).
QUALITY_OFF = f"{S6}+quality-off"
#: Runs the thesis describes as *not* reaching the hard point (every other one does, 5.1.1-5.3).
THESIS_NO_HARD_POINT = {S2_K2}


def speed_eta_run(eta: float) -> str:
    return f"{S5}+eta-{g(eta)}"


def friction_run(alpha: float, mu: float) -> str:
    return f"{FRICTION_BASE}+alpha-{g(alpha)}-mu-{g(mu)}"


def gain_run(kp: float) -> str:
    return f"{S6}+kp-{g(kp)}"


@dataclass(frozen=True)
class RunSpec:
    """One run of the report: a preset plus overrides (thesis units), under a unique name."""

    name: str
    preset: str
    overrides: tuple[tuple[str, Any], ...] = ()
    purpose: str = ""

    @property
    def overrides_text(self) -> str:
        return ", ".join(f"{k} = {value_text(v)}" for k, v in self.overrides)


def run_plan() -> list[RunSpec]:
    """Every run of the report, presets first (all of the thesis's arm, ``arm.kind = "planar2"``, in
    ``Scenario.presets()`` order; the other arm kinds' presets go beyond the thesis)."""
    from ...scenario import Scenario

    plan = [RunSpec(n, n, (), d) for n, d in Scenario.presets().items() if Scenario.preset(n).kind == "planar2"]
    names = {s.name for s in plan}
    for must in (S1, S2, S2_K2, S3_03, S3_04, S4, S5, S6):  # a renamed preset shows up as an error
        if must not in names:
            plan.append(RunSpec(must, must, (), "preset the report needs"))
    plan += [RunSpec(speed_eta_run(e), S5, (("canvas.eta", e),),
                     f"Table 5.1 with the painting speed controlled, eta = {g(e)}") for e in ETAS]
    plan.append(RunSpec(QUALITY_OFF, S6, (("control.quality.enabled", False),),
                        "Table 5.2 control (-): S6 without the quality loop"))
    plan += [RunSpec(friction_run(a, m), FRICTION_BASE, (("canvas.alpha", a), ("canvas.mu", m)),
                     f"friction study (5.1.6), alpha = {g(a)}, mu = {g(m)} N s/cm")
             for a in ALPHAS for m in MUS]
    plan += [RunSpec(gain_run(k), S6, (("control.quality.kp", k),),
                     f"quality-loop gain study (Fig. 5.30), Kp = {g(k)}") for k in QUALITY_GAINS]
    return plan


@dataclass
class RunRecord:
    """One run of the plan and its outcome (``runs.run_one``'s); ``same_as`` names an earlier run with the
    identical resolved scenario (simulated once, the outcome shared)."""

    spec: RunSpec
    outcome: RunOutcome
    same_as: str | None = None
    warnings: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def result(self) -> SimulationResult | None:
        return self.outcome.result

    @property
    def scenario(self) -> Any:
        return self.outcome.scenario

    @property
    def status(self) -> str:
        return self.outcome.status

    @property
    def message(self) -> str:
        return clean(self.outcome.message)

    @property
    def eta(self) -> float | None:
        return None if self.scenario is None else float(self.scenario.get("canvas.eta"))

    @property
    def ok(self) -> bool:
        return self.result is not None and self.status == "dry"

    @property
    def outputs(self) -> dict[str, Any]:
        return self.outcome.outputs if self.result is not None else dict.fromkeys(OUTPUT_KEYS)

    def status_text(self) -> str:
        """A short phrase: 'dry brush at 5.98 s', 'ended at t_max (...)', 'could not run: ...'."""
        if self.result is None:
            return f"could not run: {self.message}"
        if self.status == "dry":
            return f"dry brush at {num(self.outputs['t_dry_s'], 2)} s"
        return f"ended with status {self.status} ({self.message or 'no message'})"


def simulate_plan(plan: Sequence[RunSpec]) -> list[RunRecord]:
    """Run every spec in this process (a run that fails is a record with its status, never an exception)."""
    from ...scenario import Scenario, ScenarioError

    known: dict[tuple, RunOutcome] = {}
    first: dict[int, str] = {}  # id(outcome) -> the run that simulated it
    records = []
    for spec in plan:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                base = Scenario.preset(spec.preset)
            except ScenarioError as exc:
                outcome = RunOutcome(INVALID, one_line(exc))
            else:
                outcome = run_one(base, dict(spec.overrides), name=spec.name, known=known)
        twin = first.setdefault(id(outcome), spec.name)
        texts = [clean(str(w.message)) for w in caught] + [clean(t) for _, t in outcome.warnings]
        records.append(RunRecord(spec, outcome, twin if twin != spec.name else None,
                                 list(dict.fromkeys(texts)) if twin == spec.name else []))
    return records
