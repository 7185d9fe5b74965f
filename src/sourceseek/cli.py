"""The command line: ``sourceseek list | show | run | compare | benchmark | tune | sweep |
reproduce | bag | ros``; the reference page is generated from this app (``make docs``).
"""

from __future__ import annotations

import json
import math
import signal
import sys
import time
from functools import partial
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from .designs import REGISTRY
from .errors import SourceseekError
from .figures.tables import benchmark_table, metrics_table, stats_table, sweep_table, tune_table
from .output import check_file, check_folder, check_name, check_new_folder, file_in, write_text
from .scenarios.running import run_scenario
from .scenarios.scenario import builtin_names, load_scenario

MAX_SEED = 2**32 - 1  # what every seeded generator here takes (numpy's legacy, optuna's)

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="Model-free source seeking by wheeled robots (extremum seeking + GEKF).",
)
# Wide enough for the statistics tables when the output goes to a file or a pipe.
console = Console(width=None if sys.stdout.isatty() else 160)
err_console = Console(stderr=True)


# Where batches run: this machine's threads, or a dask.distributed cluster.
SchedulerOption = Annotated[
    str | None,
    typer.Option(
        "--scheduler",
        envvar="SOURCESEEK_SCHEDULER",
        help="run the batches on the dask.distributed scheduler at tcp://HOST:PORT "
        "(default: this machine's cores)",
    ),
]


def _connect(scheduler: str | None) -> str | None:
    """Reach the scheduler before any work (an unreachable one fails within seconds)."""
    if scheduler:
        from .studies.cluster import connect

        connect(scheduler)
    return scheduler or None


def _fail(exc: Exception) -> None:
    err_console.print(f"[bold red]error:[/] {escape(str(exc))}", highlight=False)
    raise typer.Exit(2)


@app.command("list")
def list_cmd() -> None:
    """List the built-in scenarios and the registered controllers."""
    t = Table(title="scenarios", title_justify="left")
    t.add_column("name")
    t.add_column("description")
    for name in builtin_names():
        t.add_row(name, load_scenario(name).description)
    console.print(t)
    c = Table(title="controllers", title_justify="left")
    c.add_column("name")
    c.add_column("design")
    for name, cls in REGISTRY.items():
        c.add_row(name, cls.summary)
    console.print(c)


@app.command()
def show(
    scenario: Annotated[str, typer.Argument(help="built-in name or TOML path")],
    plot: Annotated[
        bool, typer.Option(help="also draw the world before a run: OUT/<scenario>-world.png")
    ] = False,
    out: Annotated[Path, typer.Option(help="folder for the figure")] = Path("out"),
) -> None:
    """Print the resolved scenario (every parameter explicit) as TOML, to copy and edit."""
    try:
        sc = load_scenario(scenario)
        if plot:
            check_folder(out, "--out")
            world = sc.world(sc.seed) if sc.family else sc  # a family: the world of its seed
    except SourceseekError as exc:
        _fail(exc)
    typer.echo(sc.to_toml(), nl=False)
    if plot:
        from .figures import plotting

        robot = world.robot.build()
        fence = world.fence.build().polygon if world.fence is not None else None
        fig = plotting.world_figure(
            world.built_field(),
            (float(robot.start[0]), float(robot.start[1])),
            robot.heading,
            world.built_obstacles(),
            fence,
            robot.radius,
            title=world.name,
        )
        path = plotting.save(fig, file_in(out, sc.name, "world", suffix=".png"))
        err_console.print(f"figure: {path}")


@app.command()
def run(
    scenario: Annotated[str, typer.Argument(help="built-in name or TOML path")],
    controller: Annotated[
        list[str] | None,
        typer.Option("--controller", "-c", help="controller (repeatable); default: the scenario's"),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="noise seed (default: the scenario's)", min=0, max=MAX_SEED)
    ] = None,
    duration: Annotated[float | None, typer.Option(help="run length in s")] = None,
    out: Annotated[Path, typer.Option(help="folder for figures and CSV")] = Path("out"),
    json_file: Annotated[Path | None, typer.Option("--json", help="write metrics as JSON")] = None,
    csv: Annotated[bool, typer.Option(help="write every signal of every run as CSV")] = False,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="skip the figure")] = False,
    animate: Annotated[bool, typer.Option(help="also write an animated GIF of each run")] = False,
    rays: Annotated[
        bool, typer.Option(help="draw the lidar's rays in the animation (a scenario's [lidar])")
    ] = False,
    bag: Annotated[
        Path | None,
        typer.Option(help="write each run as a rosbag2 (MCAP) in DIR/<scenario>-<controller>"),
    ] = None,
) -> None:
    """Run a scenario (default: the paper's design and the baseline); print metrics, save the
    figure that matches the paper's simulation figure.
    """
    try:
        if duration is not None and not duration > 0:
            raise SourceseekError(f"--duration must be > 0 s; got {duration}")
        sc = load_scenario(scenario)
        if rays and sc.lidar is None:
            raise SourceseekError(
                f"--rays: scenario {sc.name} has no [lidar] to draw (add a [lidar] table)"
            )
        # every output checked before any work: a refusal writes nothing
        if csv or animate or not no_plot:
            check_folder(out, "--out")
        if json_file is not None:
            check_file(json_file, "--json")
        if bag is not None:
            check_folder(bag, "--bag")
            for name in controller or list(sc.controllers):
                check_new_folder(file_in(bag, sc.name, name, suffix=""), "the bag folder")
        runs = run_scenario(sc, controller, seed=seed, duration=duration)
    except SourceseekError as exc:
        _fail(exc)
    console.print(metrics_table(runs, f"{sc.name} (seed {runs[0].seed})"))
    if json_file is not None:
        write_text(
            json_file,
            json.dumps({"scenario": sc.name, "runs": [r.to_json_dict() for r in runs]}, indent=2),
        )
        console.print(f"metrics: {json_file}")
    if csv:
        out.mkdir(parents=True, exist_ok=True)
        for r in runs:
            console.print(
                f"signals: {r.to_csv(file_in(out, sc.name, r.controller, suffix='.csv'))}"
            )
    if not no_plot:
        from .figures import plotting

        path = plotting.save(
            plotting.paper_figure(runs, sc.built_field(), sc.name, sc.built_obstacles()),
            file_in(out, sc.name, suffix=".png"),
        )
        console.print(f"figure: {path}")
    if bag is not None:
        from .ros.bag import write_run_bag

        for r in runs:
            try:
                folder = file_in(bag, sc.name, r.controller, suffix="")
                counts = write_run_bag(r, folder)
            except SourceseekError as exc:
                _fail(exc)
            console.print(f"bag: {folder} ({sum(counts.values())} messages)")
    if animate:
        from .figures import plotting

        for r in runs:
            gif = plotting.animate(
                r,
                sc.built_field(),
                file_in(out, sc.name, r.controller, suffix=".gif"),
                obstacles=sc.built_obstacles(),
                rays=rays,
            )
            console.print(f"animation: {gif}")


@app.command()
def compare(
    scenario: Annotated[str, typer.Argument(help="built-in name or TOML path")],
    runs: Annotated[int, typer.Option(help="noisy runs (seeds) per controller")] = 100,
    noise: Annotated[
        float | None, typer.Option(help="measurement noise std (default: the scenario's)")
    ] = None,
    controller: Annotated[
        list[str] | None,
        typer.Option("--controller", "-c", help="controller (repeatable); default: the scenario's"),
    ] = None,
    out: Annotated[Path, typer.Option(help="folder for figures")] = Path("out"),
    json_file: Annotated[Path | None, typer.Option("--json", help="write per-run metrics")] = None,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="skip the figures")] = False,
    scheduler: SchedulerOption = None,
) -> None:
    """Run every controller over many seeds; print median and IQR of every metric, reach and
    stop rates; save distance, time-to-source and trajectory figures.
    """
    from rich.progress import Progress

    from .studies.compare import compare as do_compare
    from .studies.compare import write_figures

    try:
        sc = load_scenario(scenario)
        _check_outputs(out, no_plot, json_file)
        names = controller or list(sc.controllers)
        scheduler = _connect(scheduler)
        with Progress(console=err_console, transient=True) as bar:
            task = bar.add_task(
                f"{sc.name}: {len(names)} x {runs} runs", total=len(names) * max(runs, 0)
            )
            cmp = do_compare(
                sc,
                names,
                runs,
                noise_std=noise,
                progress=lambda n: bar.advance(task, n),
                scheduler=scheduler,
                keep_runs=not no_plot or json_file is not None,  # else statistics only
            )
    except SourceseekError as exc:
        _fail(exc)
    console.print(
        stats_table(cmp, f"{sc.name}: {runs} runs per controller, noise std {cmp.noise.std:g}")
    )
    if json_file is not None:
        write_text(json_file, json.dumps(cmp.to_json_dict(), indent=2))
        console.print(f"metrics: {json_file}")
    if not no_plot:
        for path in write_figures(cmp, out):
            console.print(f"figure: {path}")


def _check_outputs(out: Path, no_plot: bool, json_file: Path | None) -> None:
    """The figure folder and the JSON file can be written (before any run)."""
    if not no_plot:
        check_folder(out, "--out")
    if json_file is not None:
        check_file(json_file, "--json")


@app.command()
def benchmark(
    suite: Annotated[
        list[str] | None,
        typer.Argument(
            help="built-in suite name(s) or TOML path(s); default: every built-in suite"
        ),
    ] = None,
    controller: Annotated[
        list[str] | None,
        typer.Option("--controller", "-c", help="design (repeatable); default: the suite's"),
    ] = None,
    runs: Annotated[
        int | None, typer.Option(help="seeds per family and design (default: the suite's)")
    ] = None,
    out: Annotated[Path, typer.Option(help="folder for figures")] = Path("out"),
    json_file: Annotated[Path | None, typer.Option("--json", help="write per-run metrics")] = None,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="skip the figures")] = False,
    scheduler: SchedulerOption = None,
) -> None:
    """Measure designs on benchmark suites (families of worlds drawn per seed): reach, stop and
    false-stop rates, time to source over the straight-line bound, final distance.
    """
    from rich.progress import Progress

    from .studies.benchmark import builtin_suites, load_suite, run_suite

    results = []
    try:
        suites = [load_suite(name) for name in (suite or builtin_suites())]
        _check_outputs(out, no_plot, json_file)
        scheduler = _connect(scheduler)
        for su in suites:
            names = controller or list(su.designs)
            n = su.runs if runs is None else runs
            with Progress(console=err_console, transient=True) as bar:
                task = bar.add_task(
                    f"{su.name}: {len(su.families)} families x {len(names)} designs x {n} runs",
                    total=len(su.families) * len(names) * max(n, 0),
                )
                res = run_suite(
                    su, names, n, progress=partial(bar.advance, task), scheduler=scheduler
                )
            console.print(benchmark_table(res.stats, f"{su.name}: {su.description}"))
            results.append(res)
    except SourceseekError as exc:
        _fail(exc)
    if json_file is not None:
        write_text(json_file, json.dumps({"suites": [r.to_json_dict() for r in results]}, indent=2))
        console.print(f"metrics: {json_file}")
    if not no_plot:
        from .figures import plotting
        from .studies.benchmark import reach_figure

        for r in results:
            path = plotting.save(
                reach_figure(r), file_in(out, "benchmark", r.suite.name, suffix=".png")
            )
            console.print(f"figure: {path}")


@app.command()
def tune(
    target: Annotated[
        str, typer.Argument(help="built-in scenario or suite name, or a TOML path (either)")
    ],
    controller: Annotated[str, typer.Option("--controller", "-c", help="the design to tune")],
    trials: Annotated[int, typer.Option(help="finished trials the study ends with")] = 100,
    runs_per_trial: Annotated[
        int, typer.Option(help="seeds per trial (of every family, for a suite)")
    ] = 50,
    params: Annotated[
        list[str] | None,
        typer.Option(
            "--params",
            help="NAME=LOW:HIGH[:log] or NAME=A,B,... (repeatable); replaces the design's "
            "declared ranges",
        ),
    ] = None,
    objective: Annotated[
        str, typer.Option(help="reach (reach rate, then time), time or distance")
    ] = "reach",
    sampler: Annotated[str, typer.Option(help="tpe, cmaes or random")] = "tpe",
    storage: Annotated[
        str | None,
        typer.Option(help="optuna storage (sqlite:///FILE resumes and shares a study)"),
    ] = None,
    study: Annotated[str | None, typer.Option(help="study name (default: TARGET-DESIGN)")] = None,
    seed: Annotated[
        int | None,
        typer.Option(
            help="sampler seed (give each process sharing a study its own)", min=0, max=MAX_SEED
        ),
    ] = 0,
    validate: Annotated[
        int, typer.Option(help="run the best parameters on this many fresh seeds")
    ] = 0,
    out: Annotated[Path, typer.Option(help="folder for the best parameters and figures")] = Path(
        "out"
    ),
    no_plot: Annotated[bool, typer.Option("--no-plot", help="skip the figures")] = False,
    scheduler: SchedulerOption = None,
) -> None:
    """Find a design's parameters for a scenario, a family or a suite with optuna: reach rate
    first, then time to source over the straight-line bound, false stops penalised. Writes the
    best parameters as a scenario's TOML section and as the ROS node's YAML section.
    """
    from rich.progress import Progress

    from .studies.scoring import load_target
    from .studies.tuning import parse_param, write_outputs
    from .studies.tuning import tune as do_tune

    try:
        tgt = load_target(target)
        space = [parse_param(p, controller) for p in params or []]
        check_folder(out, "--out")
        name = check_name(f"{tgt.name}-{controller}" if study is None else study, "--study")
        scheduler = _connect(scheduler)
    except SourceseekError as exc:
        _fail(exc)
    prefix = f"tune-{name}"
    # The first Ctrl-C ends the study after the trial under way (a study stopped between trials
    # leaves its storage consistent); a second one drops that trial too.
    stop = {"asked": False}

    def on_sigint(signum, frame):
        if stop["asked"]:
            raise KeyboardInterrupt
        stop["asked"] = True
        err_console.print("stopping after the trial under way (Ctrl-C again to drop it)")

    previous = signal.signal(signal.SIGINT, on_sigint)
    started = time.perf_counter()
    try:
        with Progress(console=err_console, transient=True) as bar:
            task = bar.add_task(f"{name}: {trials} trials x {runs_per_trial} runs", total=trials)
            result = do_tune(
                tgt,
                controller,
                trials=trials,
                runs_per_trial=runs_per_trial,
                space=space,
                objective=objective,
                storage=storage,
                study_name=name,
                sampler=sampler,
                seed=seed,
                validate=validate,
                scheduler=scheduler,
                progress=partial(bar.advance, task),
                should_stop=lambda: stop["asked"],
            )
    except SourceseekError as exc:
        _fail(exc)
    except KeyboardInterrupt:
        err_console.print(
            "interrupted: the trial under way is dropped"
            + (
                f"; run the same command again to continue the study in {storage}"
                if storage
                else ""
            )
        )
        raise typer.Exit(130) from None
    finally:
        signal.signal(signal.SIGINT, previous)
    interrupted = stop["asked"]
    if interrupted:
        err_console.print(
            "stopped early"
            + (
                f"; run the same command again to continue the study in {storage}"
                if storage
                else " (give --storage sqlite:///FILE to be able to continue a study)"
            )
        )
    console.print(tune_table(result))
    console.print(f"wall time: {time.perf_counter() - started:.0f} s")
    for path in write_outputs(result, out, prefix, plots=not no_plot):
        console.print(f"{path.suffix[1:]}: {path}")
    if interrupted:
        raise typer.Exit(130)


@app.command()
def sweep(
    target: Annotated[
        str, typer.Argument(help="built-in scenario or suite name, or a TOML path (either)")
    ],
    controller: Annotated[str, typer.Option("--controller", "-c", help="the design")],
    grid: Annotated[
        list[str], typer.Option("--grid", help="NAME=V1,V2,... (repeatable: the full grid)")
    ],
    runs: Annotated[int, typer.Option(help="seeds per grid point (of every family)")] = 20,
    objective: Annotated[
        str, typer.Option(help="the loss column: reach, time or distance")
    ] = "reach",
    out: Annotated[Path, typer.Option(help="folder for the figure")] = Path("out"),
    json_file: Annotated[Path | None, typer.Option("--json", help="write every point")] = None,
    no_plot: Annotated[bool, typer.Option("--no-plot", help="skip the figure")] = False,
    scheduler: SchedulerOption = None,
) -> None:
    """Run a full grid of a design's parameters: reach, stop and false-stop rates, time over
    the straight-line bound per point; a heat map (two parameters) or a line plot (one).
    """
    from rich.progress import Progress

    from .studies.scoring import OBJECTIVES, load_target
    from .studies.sweep import parse_axis, sweep_figure
    from .studies.sweep import sweep as do_sweep

    try:
        if objective not in OBJECTIVES:
            raise SourceseekError(f"--objective {objective!r}: one of {', '.join(OBJECTIVES)}")
        tgt = load_target(target)
        axes = [parse_axis(g, controller) for g in grid]
        _check_outputs(out, no_plot, json_file)
        scheduler = _connect(scheduler)
        n_points = 1
        for a in axes:
            n_points *= len(a.values)
        with Progress(console=err_console, transient=True) as bar:
            task = bar.add_task(
                f"{tgt.name}: {n_points} points x {runs} runs",
                total=n_points * max(runs, 0) * len(tgt.families),
            )
            res = do_sweep(
                tgt,
                controller,
                axes,
                runs,
                objective=objective,
                scheduler=scheduler,
                progress=partial(bar.advance, task),
            )
    except SourceseekError as exc:
        _fail(exc)
    console.print(sweep_table(res, f"{controller} on {tgt.name}: {runs} runs per point"))
    if json_file is not None:
        write_text(json_file, json.dumps(res.to_json_dict(), indent=2))
        console.print(f"metrics: {json_file}")
    if not no_plot:
        from .figures import plotting

        path = plotting.save(
            sweep_figure(res), file_in(out, "sweep", tgt.name, controller, suffix=".png")
        )
        console.print(f"figure: {path}")


@app.command()
def reproduce(out: Annotated[Path, typer.Option(help="output folder")] = Path("out")) -> None:
    """Reproduce the paper's results: figures and out/report.md with the paper's numbers beside
    ours.
    """
    from .report.reproduce import reproduce as do_reproduce

    path = do_reproduce(out)
    console.print(f"report: {path}")


bag_app = typer.Typer(no_args_is_help=True, help="rosbag2 (MCAP) logs.")
app.add_typer(bag_app, name="bag")


@bag_app.command("reindex")
def bag_reindex(
    bag: Annotated[Path, typer.Argument(help="the bag folder (or its .mcap file)")],
    out: Annotated[
        Path | None, typer.Option(help="the recovered bag's folder (default: BAG-reindexed)")
    ] = None,
) -> None:
    """Recover a bag whose writer was killed: every message on disk into a new, complete bag
    (the original is left as it is).
    """
    from .ros.bag import reindex_bag

    target = out or bag.with_name(f"{bag.name}-reindexed")
    try:
        check_new_folder(target, "--out")
        counts = reindex_bag(bag, target)
    except SourceseekError as exc:
        _fail(exc)
    console.print(
        f"bag: {target} ({sum(counts.values())} messages: "
        + ", ".join(f"{t} {n}" for t, n in sorted(counts.items()))
        + ")"
    )


ros_app = typer.Typer(
    no_args_is_help=True,
    help="ROS 2 nodes: the controller for a real robot, "
    'and a simulated robot (needs rclpy: `pip install "sourceseek\\[ros]"` '
    "or a sourced ROS 2 install).",
)
app.add_typer(ros_app, name="ros")


def _run_node(build, stepped: bool = False, ros_args: list[str] | None = None):
    """Start rclpy (with ``ros_args``, the ``--ros-args ...`` part of the command line), build
    the node (a bad input ends here, exit code 2), spin it until it is done or signalled;
    return it. ``stepped``: the node drives the loop (``run_step``).
    """
    from .ros import runtime

    stop = runtime.init(["sourceseek", *(ros_args or [])])
    try:
        node = build()
    except SourceseekError as exc:
        runtime.rclpy.shutdown()
        _fail(exc)
    runtime.spin_until(node, stop, step=node.run_step if stepped else None)
    return node


@ros_app.command(
    "seek", context_settings={"allow_extra_args": True, "ignore_unknown_options": True}
)
def ros_seek(
    ctx: typer.Context,
    params: Annotated[
        Path | None,
        typer.Option(
            help="the node's parameter file (examples/ros/*.yaml; a standard ROS 2 params "
            "file); ROS 2's own --ros-args --params-file FILE and -p NAME:=VALUE apply over it"
        ),
    ] = None,
    bag: Annotated[Path | None, typer.Option(help="log to a new rosbag2 (MCAP) folder")] = None,
    use_sim_time: Annotated[
        bool | None,
        typer.Option("--use-sim-time/--no-sim-time", help="override the file's use_sim_time"),
    ] = None,
    check: Annotated[
        bool,
        typer.Option(help="check the parameter file, print what it sets and exit (no ROS 2)"),
    ] = False,
) -> None:
    """Run the controller node: measurement in, /cmd_vel out, until SIGINT or SIGTERM (which
    publish a zero Twist first). Every setting is a ROS 2 parameter (`ros2 param list`).
    """
    from .ros import require
    from .ros.config import SeekConfig, load_seek_config

    try:
        if ctx.args and ctx.args[0] != "--ros-args":
            raise SourceseekError(
                f"unexpected argument {ctx.args[0]!r}: ROS 2 arguments follow --ros-args "
                "(sourceseek ros seek --ros-args --params-file FILE -p NAME:=VALUE)"
            )
        # a bad file fails here, before any ROS 2 call
        cfg = load_seek_config(params) if params is not None else SeekConfig()
        if use_sim_time is not None:
            cfg = cfg.model_copy(update={"use_sim_time": use_sim_time})
        if bag is not None:
            check_new_folder(bag, "--bag")
        if check:
            if ctx.args:
                raise SourceseekError("--check reads the file only: give it without --ros-args")
            _, _, v, w = cfg.robot.limits()
            limits = (
                "no speed limits"
                if v == w == math.inf
                else f"|v| <= {v:g} m/s, |omega| <= {w:g} rad/s"
            )
            console.print(
                f"{params or 'the defaults'}: valid. Design {cfg.design.name} every "
                f"{cfg.sample_time:g} s, {limits}; reading from {cfg.measurement.topic}, "
                f"commands to {cfg.command.topic}"
            )
            return
        require()
    except SourceseekError as exc:
        _fail(exc)
    from .ros.seek_node import SeekNode

    _run_node(lambda: SeekNode(cfg, bag=bag), ros_args=list(ctx.args))


@ros_app.command("sim")
def ros_sim(
    scenario: Annotated[str, typer.Argument(help="built-in name or TOML path (sampled clock)")],
    design: Annotated[
        str | None,
        typer.Option(help="whose sample time sets the simulator's (default: the scenario's first)"),
    ] = None,
    seed: Annotated[
        int | None, typer.Option(help="noise seed (default: the scenario's)", min=0, max=MAX_SEED)
    ] = None,
    duration: Annotated[float | None, typer.Option(help="run length in s (sim time)")] = None,
    rate: Annotated[
        float | None,
        typer.Option(
            help="free-running at RATE x real time instead of lock-step with the controller"
        ),
    ] = None,
    stop_within: Annotated[
        float | None,
        typer.Option(help="end once within this distance (m) of the source for a dwell"),
    ] = None,
    measurement_topic: Annotated[str, typer.Option(help="the sensor's topic")] = "/light",
    measurement_type: Annotated[
        str,
        typer.Option(help="sensor_msgs/msg/Illuminance, std_msgs/msg/Float32, Float64 or Int32"),
    ] = "sensor_msgs/msg/Illuminance",
    command_type: Annotated[
        str, typer.Option(help="geometry_msgs/msg/Twist or TwistStamped")
    ] = "geometry_msgs/msg/Twist",
    bag: Annotated[Path | None, typer.Option(help="log to a new rosbag2 (MCAP) folder")] = None,
    summary: Annotated[Path | None, typer.Option(help="write the run's metrics as JSON")] = None,
    wait: Annotated[float, typer.Option(help="s to wait for a controller to connect")] = 30.0,
) -> None:
    """Run the simulated robot node: /cmd_vel in; the sensor, /odom, /sim/pose and /clock out."""
    from .ros import require

    try:
        for name, value, ok in (
            ("--wait", wait, wait >= 0),
            ("--stop-within", stop_within, stop_within is None or stop_within > 0),
            ("--rate", rate, rate is None or rate > 0),
            ("--duration", duration, duration is None or duration > 0),
        ):
            if not (ok and (value is None or math.isfinite(value))):
                raise SourceseekError(
                    f"{name} must be a finite number > 0 (>= 0 for --wait); got {value}"
                )
        sc = load_scenario(scenario)
        if summary is not None:
            check_file(summary, "--summary")
        if bag is not None:
            check_new_folder(bag, "--bag")
        require()
    except SourceseekError as exc:
        _fail(exc)
    from .ros.sim_node import SimNode

    node = _run_node(
        lambda: SimNode(
            sc,
            design=design,
            seed=seed,
            duration=duration,
            lockstep=rate is None,
            rate=rate or 1.0,
            stop_within=stop_within,
            measurement_topic=measurement_topic,
            measurement_type=measurement_type,
            command_type=command_type,
            bag=bag,
            summary=summary,
            wait_for_controller=wait,
        ),
        stepped=True,
    )
    if node.summary is not None:
        console.print_json(json.dumps(node.summary))


if __name__ == "__main__":  # pragma: no cover
    app()
