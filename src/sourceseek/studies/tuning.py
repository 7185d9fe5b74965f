"""Tuning a design for a user's setup with optuna: the parameters that seek best on a scenario,
a family of worlds, or a whole benchmark suite.

Each trial draws one parameter set and runs the design over the same ``runs_per_trial`` seeds
of every family (the same seeds for every trial, so that trials are compared on the same
worlds and noise), scored by :mod:`sourceseek.studies.scoring` (reach rate first by default).

The runs go in ``chunks`` steps, the loss reported after each, so that optuna's median pruner
drops a hopeless trial after its first partial batch. The search space defaults to the ranges
each design declares beside its parameters (:func:`sourceseek.designs.base.tune_range`);
``NAME=LOW:HIGH[:log]`` or ``NAME=A,B,...`` replaces it.

A study lives in optuna's storage: ``sqlite:///FILE`` keeps it across Ctrl-C and crashes (a
restart continues from its last finished trial) and lets several processes share it; a
PostgreSQL URL does the same on a cluster.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..designs import controller_class
from ..errors import ParameterError, SourceseekError
from ..output import check_name
from .batch import RunSummary, check_batch_size
from .scoring import OBJECTIVES, Score, Target, run_params, scalar, score

SAMPLERS = ("tpe", "cmaes", "random")
INVALID_LOSS = 10.0  # a parameter set the design refuses: worse than any that runs
FRESH_SEEDS = 1_000_000  # validation seeds start here, far from the tuning seeds 0..M-1
STORAGE_ATTEMPTS, STORAGE_RETRY_S = 4, 0.25  # opening a storage: 1 s of retries at most
# what the loser of a race to create a storage's tables is told (sqlite, via sqlalchemy)
STORAGE_RACE = ("UNIQUE constraint failed", "already exists", "database is locked")


@dataclass(frozen=True)
class SearchParam:
    """One dimension of the search: a number range (uniform or log-uniform, integer for an
    integer parameter) or a list of choices.
    """

    name: str
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    integer: bool = False
    choices: tuple[Any, ...] | None = None

    def suggest(self, trial: Any) -> Any:
        if self.choices is not None:
            return trial.suggest_categorical(self.name, list(self.choices))
        if self.integer:
            return trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log)
        return trial.suggest_float(self.name, self.low, self.high, log=self.log)

    def describe(self) -> str:
        if self.choices is not None:
            return ",".join(str(c) for c in self.choices)
        return f"{self.low:g}:{self.high:g}" + (":log" if self.log else "")


def require_optuna() -> Any:
    """optuna, or an error that says how to get it (the ``tune`` extra)."""
    try:
        import optuna
    except ImportError:
        raise SourceseekError(
            'sourceseek tune needs optuna: pip install "sourceseek[tune]"'
        ) from None
    return optuna


def declared_space(design: str, sample_time: float) -> list[SearchParam]:
    """The ranges ``design`` declares beside its parameters, per-sample ones divided by
    ``sample_time``.
    """
    cls = controller_class(design)
    out = []
    for name, f in cls.Params.model_fields.items():
        extra = f.json_schema_extra if isinstance(f.json_schema_extra, dict) else {}
        t: Any = extra.get("tune")
        if not isinstance(t, dict):
            continue
        scale = 1.0 / sample_time if t.get("per_sample") else 1.0
        out.append(
            SearchParam(
                name,
                float(t["low"]) * scale,
                float(t["high"]) * scale,
                bool(t.get("log")),
                f.annotation is int,
            )
        )
    return out


def parse_param(text: str, design: str) -> SearchParam:
    """``NAME=LOW:HIGH[:log]`` or ``NAME=A,B,...`` for a parameter of ``design``."""
    cls = controller_class(design)
    name, sep, rng = text.partition("=")
    name = name.strip()
    if not sep or not name or not rng.strip():
        raise SourceseekError(
            f"--params {text!r}: expected NAME=LOW:HIGH, NAME=LOW:HIGH:log or NAME=A,B,..."
        )
    if name not in cls.Params.model_fields:
        raise SourceseekError(
            f"--params {text!r}: {design} has no parameter {name!r}; its parameters: "
            + ", ".join(cls.Params.model_fields)
        )
    integer = cls.Params.model_fields[name].annotation is int
    if ":" not in rng:
        choices = tuple(scalar(v.strip()) for v in rng.split(",") if v.strip())
        if len(choices) < 2:
            raise SourceseekError(
                f"--params {text!r}: give a range LOW:HIGH or at least two choices A,B"
            )
        return SearchParam(name, choices=choices)
    parts = rng.split(":")
    log = len(parts) == 3 and parts[2].strip().lower() == "log"
    if len(parts) not in (2, 3) or (len(parts) == 3 and not log):
        raise SourceseekError(f"--params {text!r}: expected LOW:HIGH or LOW:HIGH:log")
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise SourceseekError(f"--params {text!r}: LOW and HIGH must be numbers") from None
    if not (math.isfinite(low) and math.isfinite(high)):
        raise SourceseekError(f"--params {text!r}: the range must be finite")
    if not low < high:
        raise SourceseekError(
            f"--params {text!r}: the range {low:g}:{high:g} is empty or inverted "
            "(LOW must be < HIGH)"
        )
    if log and low <= 0:
        raise SourceseekError(f"--params {text!r}: a log range needs LOW > 0")
    return SearchParam(name, low, high, log, integer)


def check_space(space: Sequence[SearchParam], design: str, target: Target) -> None:
    """Every end of every range (and every choice) is a parameter value the design accepts on
    every family of the target: a range that runs off a parameter's limits fails here, not
    as failed trials.
    """
    if not space:
        raise SourceseekError(
            f"{design} declares no tunable parameters; give the ranges with --params"
        )
    names = [p.name for p in space]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise SourceseekError(f"--params names {', '.join(sorted(dup))} more than once")
    for p in space:
        values = p.choices if p.choices is not None else (p.low, p.high)
        for v in values:
            for sc in target.families.values():
                try:
                    with warnings.catch_warnings():
                        warnings.simplefilter("ignore")
                        sc.make_controller(design, **{p.name: v})
                except ParameterError as exc:
                    raise SourceseekError(
                        f"the search range of {p.name} ({p.describe()}) includes {v!r}, which "
                        f"{design} refuses: {exc}"
                    ) from None


@dataclass
class TuneResult:
    """A finished (or interrupted) study: its best parameters and how they did."""

    study: Any
    design: str
    target: Target
    space: list[SearchParam]
    best_params: dict[str, Any]
    best_score: Score
    trials_done: int
    validation: Score | None = None
    importances: dict[str, float] = field(default_factory=dict)


def open_study(
    target: Target,
    design: str,
    *,
    storage: str | None,
    study_name: str,
    sampler: str,
    seed: int | None,
    objective: str,
    runs_per_trial: int,
    space: Sequence[SearchParam],
) -> Any:
    """Create the study, or load it from ``storage`` and check that it tunes the same thing."""
    optuna = require_optuna()

    smp: Any
    if sampler == "tpe":
        # multivariate: the gains of an ESC law act together (dither speed a sqrt(w), c a)
        smp = optuna.samplers.TPESampler(seed=seed, multivariate=True)
    elif sampler == "cmaes":
        if any(p.choices is not None for p in space):
            raise SourceseekError("--sampler cmaes searches number ranges only, not choices")
        smp = optuna.samplers.CmaEsSampler(seed=seed, warn_independent_sampling=False)
    elif sampler == "random":
        smp = optuna.samplers.RandomSampler(seed=seed)
    else:
        raise SourceseekError(f"--sampler {sampler!r}: one of {', '.join(SAMPLERS)}")
    pruner = optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=0)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    for attempt in range(STORAGE_ATTEMPTS):
        try:
            study = optuna.create_study(
                study_name=study_name,
                storage=storage,
                sampler=smp,
                pruner=pruner,
                direction="minimize",
                load_if_exists=True,
            )
            break
        except Exception as exc:  # sqlalchemy's and optuna's errors
            # processes that open a new storage at once race to create its tables: the loser
            # sees the winner's half-made schema, and succeeds a moment later
            if attempt + 1 < STORAGE_ATTEMPTS and any(m in str(exc) for m in STORAGE_RACE):
                time.sleep(STORAGE_RETRY_S)
                continue
            raise SourceseekError(
                f"cannot open the study storage {storage!r}: {type(exc).__name__}: "
                f"{str(exc).splitlines()[0] if str(exc) else ''} (expected sqlite:///FILE in "
                "a writable folder, or a database URL optuna can open)"
            ) from None
    what = {
        "target": target.name,
        "design": design,
        "objective": objective,
        "runs_per_trial": runs_per_trial,
        "space": {p.name: p.describe() for p in space},
    }
    had = study.user_attrs.get("sourceseek")
    if had is None:
        study.set_user_attr("sourceseek", what)
        start = _starting_point(target, design, space)
        if start:  # the setting the user has is the first trial: the best is never worse
            study.enqueue_trial(start, skip_if_exists=True)
    elif had != what:
        raise SourceseekError(
            f"study {study_name!r} in {storage} tunes {had['design']} on {had['target']} "
            f"(objective {had['objective']}, {had['runs_per_trial']} runs per trial, space "
            f"{had['space']}); this command asks for {design} on {target.name} (objective "
            f"{objective}, {runs_per_trial} runs, space {what['space']}): give another --study"
        )
    return study


def _starting_point(target: Target, design: str, space: Sequence[SearchParam]) -> dict[str, Any]:
    """The target's own values of the searched parameters, if every one lies in its range."""
    first = next(iter(target.families.values()))
    values = first.make_controller(design).params.model_dump()
    start = {}
    for p in space:
        v = values.get(p.name)
        ok = (
            v in p.choices
            if p.choices is not None
            else isinstance(v, int | float) and p.low <= v <= p.high
        )
        if not ok:
            return {}
        start[p.name] = v
    return start


def finished_trials(study: Any) -> int:
    """Trials that count towards ``--trials``: complete or pruned (not failed, not running)."""
    from optuna.trial import TrialState

    return len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED)))


def tune(
    target: Target,
    design: str,
    *,
    trials: int = 100,
    runs_per_trial: int = 50,
    space: Sequence[SearchParam] | None = None,
    objective: str = "reach",
    storage: str | None = None,
    study_name: str | None = None,
    sampler: str = "tpe",
    seed: int | None = 0,
    chunks: int = 4,
    validate: int = 0,
    scheduler: str | None = None,
    progress: Callable[[int], None] | None = None,
    should_stop: Callable[[], bool] | None = None,
) -> TuneResult:
    """Run a study to ``trials`` finished trials (a study loaded from ``storage`` counts the
    ones it has) and return its best parameters, validated on ``validate`` fresh seeds.

    ``should_stop`` is asked after every trial: true ends the study there (what is finished is
    kept in the storage, and no validation is run). A KeyboardInterrupt drops the trial under
    way (optuna marks it failed; a restart runs it again).
    """
    optuna = require_optuna()
    controller_class(design)  # an unknown design fails here, naming the known ones
    if objective not in OBJECTIVES:
        raise SourceseekError(f"--objective {objective!r}: one of {', '.join(OBJECTIVES)}")
    for name, v in (("--trials", trials), ("--runs-per-trial", runs_per_trial)):
        if not isinstance(v, int) or v < 1:
            raise SourceseekError(f"{name} must be an integer >= 1; got {v!r}")
    if validate < 0:
        raise SourceseekError(f"--validate must be >= 0 runs; got {validate}")
    for runs in (runs_per_trial, validate):  # each trial, and the validation, is one batch
        check_batch_size(runs * len(target.families))
    first = next(iter(target.families.values()))
    for family in target.families.values():  # a design that cannot run here fails before the study
        world = family.world(0) if family.family else family
        probe = world.make_controller(design)
        world.simulate(probe, duration=probe.sample_time * (1 + world.sensor.delay))
    sample_time = first.make_controller(design).sample_time
    space = list(space) if space else declared_space(design, sample_time)
    check_space(space, design, target)
    name = check_name(f"{target.name}-{design}" if study_name is None else study_name, "--study")
    study = open_study(
        target,
        design,
        storage=storage,
        study_name=name,
        sampler=sampler,
        seed=seed,
        objective=objective,
        runs_per_trial=runs_per_trial,
        space=space,
    )
    seeds = list(range(runs_per_trial))
    steps = [s for s in np.array_split(seeds, min(chunks, runs_per_trial)) if s.size]

    def evaluate(trial: Any) -> float:
        params = {p.name: p.suggest(trial) for p in space}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                for sc in target.families.values():
                    sc.make_controller(design, **params)
        except ParameterError as exc:
            trial.set_user_attr("invalid", str(exc))
            return INVALID_LOSS
        runs: list[RunSummary] = []
        s = None
        for k, chunk in enumerate(steps):
            runs += run_params(target, design, params, chunk.tolist(), scheduler=scheduler)
            s = score(runs, target, objective)
            trial.report(s.loss, k)
            if k < len(steps) - 1 and trial.should_prune():
                trial.set_user_attr("score", s.as_dict())
                raise optuna.TrialPruned()
        assert s is not None
        trial.set_user_attr("score", s.as_dict())
        return s.loss

    remaining = trials - finished_trials(study)
    if remaining > 0:
        callbacks: list[Any] = [
            optuna.study.MaxTrialsCallback(
                trials,
                states=(optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED),
            )
        ]
        if progress is not None:
            callbacks.append(lambda st, tr: progress(1))
        if should_stop is not None:
            callbacks.append(lambda st, tr: st.stop() if should_stop() else None)
        study.optimize(evaluate, n_trials=remaining, callbacks=callbacks, catch=())
    stopped = should_stop is not None and should_stop()
    return result_of(
        study, target, design, space, validate=0 if stopped else validate, scheduler=scheduler
    )


def result_of(
    study: Any,
    target: Target,
    design: str,
    space: Sequence[SearchParam],
    *,
    validate: int = 0,
    scheduler: str | None = None,
) -> TuneResult:
    """The study's best trial so far, its parameters' importances and (``validate`` > 0) the
    best parameters run on that many fresh seeds.
    """
    optuna = require_optuna()

    try:
        best = study.best_trial
    except ValueError:
        raise SourceseekError(f"study {study.study_name!r} has no finished trial yet") from None
    if "score" not in best.user_attrs:
        raise SourceseekError(
            f"study {study.study_name!r}: no trial ran ({best.user_attrs.get('invalid', '')})"
        )
    best_score = Score(**best.user_attrs["score"])
    importances: dict[str, float] = {}
    if finished_trials(study) >= 3 and len(space) > 1:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                importances = {
                    k: float(v) for k, v in optuna.importance.get_param_importances(study).items()
                }
        except (RuntimeError, ValueError):  # too few distinct trials to rank the parameters
            importances = {}
    validation = None
    if validate > 0:
        seeds = range(FRESH_SEEDS, FRESH_SEEDS + validate)
        runs = run_params(target, design, best.params, list(seeds), scheduler=scheduler)
        objective = study.user_attrs.get("sourceseek", {}).get("objective", "reach")
        validation = score(runs, target, objective)
    return TuneResult(
        study,
        design,
        target,
        list(space),
        dict(best.params),
        best_score,
        finished_trials(study),
        validation,
        importances,
    )


def best_toml(result: TuneResult) -> str:
    """The best parameters as a scenario's ``[controllers.DESIGN]`` section: the target's own
    section with the tuned values in it, ready to paste.
    """
    import tomli_w

    first = next(iter(result.target.families.values()))
    section = {**first.controllers.get(result.design, {}), **result.best_params}
    s = result.best_score
    head = (
        f"# sourceseek tune {result.target.name} -c {result.design}: best of "
        f"{result.trials_done} trials, on {s.runs} runs: reach {s.reach_rate:.0%}, false "
        f"stops {s.false_stop_rate:.0%}"
    )
    if result.validation is not None:
        v = result.validation
        head += (
            f"\n# on {v.runs} fresh seeds: reach {v.reach_rate:.0%}, false stops "
            f"{v.false_stop_rate:.0%}"
        )
    return head + "\n" + tomli_w.dumps({"controllers": {result.design: section}})


def best_yaml(result: TuneResult) -> str:
    """The best parameters as the ROS node's ``design`` section (every parameter explicit, as
    ``sourceseek ros seek --params`` reads it, and as ROS 2 parameters ``design.NAME``).
    """
    import yaml

    first = next(iter(result.target.families.values()))
    ctrl = first.make_controller(result.design, **result.best_params)
    params = ctrl.params.model_dump(mode="json", exclude_none=True)
    body = yaml.safe_dump({"design": {"name": result.design, **params}}, sort_keys=False)
    return f"# sourceseek tune {result.target.name} -c {result.design}: the best parameters\n" + (
        body
    )


def write_outputs(result: TuneResult, out: Path, prefix: str, plots: bool = True) -> list[Path]:
    """The best parameters as TOML and YAML, the study as JSON and (``plots``) optuna's
    optimisation history and parameter importances, each file whole or not at all.
    """
    import json

    from ..output import file_in, write_text

    paths = [
        write_text(file_in(out, prefix, "best", suffix=".toml"), best_toml(result)),
        write_text(file_in(out, prefix, "best", suffix=".yaml"), best_yaml(result)),
    ]
    trials = [
        {
            "number": t.number,
            "state": t.state.name,
            "loss": t.value,
            "params": t.params,
            "score": t.user_attrs.get("score"),
        }
        for t in result.study.get_trials(deepcopy=False)
    ]
    summary = {
        "study": result.study.study_name,
        "target": result.target.name,
        "design": result.design,
        "space": {p.name: p.describe() for p in result.space},
        "trials_done": result.trials_done,
        "best_params": result.best_params,
        "best_score": result.best_score.as_dict(),
        "validation": None if result.validation is None else result.validation.as_dict(),
        "importances": result.importances,
        "trials": trials,
    }
    paths.append(write_text(file_in(out, prefix, suffix=".json"), json.dumps(summary, indent=2)))
    if plots:
        paths += _figures(result, out, prefix)
    return paths


def _figures(result: TuneResult, out: Path, prefix: str) -> list[Path]:
    optuna = require_optuna()

    from ..figures import plotting  # noqa: F401  (sets the headless backend)
    from ..figures.plotting import save
    from ..output import file_in

    vis = optuna.visualization.matplotlib
    paths = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # optuna marks its matplotlib plots experimental
        fig: Any = vis.plot_optimization_history(result.study).figure
        paths.append(save(fig, file_in(out, prefix, "history", suffix=".png")))
        if result.importances:
            fig = vis.plot_param_importances(result.study).figure
            paths.append(save(fig, file_in(out, prefix, "importance", suffix=".png")))
    return paths
