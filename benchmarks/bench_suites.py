"""The benchmark suites at 100 runs per family and design, timed; writes docs/suites.md.

Every number in docs/suites.md comes from this run (``make bench``, or
``python benchmarks/bench_suites.py``); nothing there is typed by hand.
"""

import time
from pathlib import Path

from sourceseek.studies.benchmark import builtin_suites, load_suite, run_suite

DOC = Path(__file__).resolve().parent.parent / "docs" / "suites.md"
RUNS = 100


def _f(x, fmt):
    return "-" if x is None else format(x, fmt)


def _markdown(notes: str) -> str:
    """A suite's notes as Markdown: its paragraphs and its "- " lists kept, lines rejoined."""
    blocks: list[str] = []
    for line in notes.strip().splitlines():
        line = line.strip()
        if not line:
            blocks.append("")
        elif line.startswith("- ") or not blocks or not blocks[-1]:
            blocks.append(line)
        else:
            blocks[-1] += " " + line
    text = "\n".join(blocks)
    return text.replace(":\n- ", ":\n\n- ")  # (a list after a sentence needs a blank line)


def _walls_cells(st, redraws: bool = True) -> str:
    """The obstacle columns of a row: collided, collisions per run, clearance (, redraws)."""
    cells = [
        f"{st.collision_rate:.0%}",
        f"{st.collisions_per_run:.2f}",
        _f(st.median_min_clearance_m, ".3f"),
        *([str(st.redraws)] if redraws else []),
    ]
    return "".join(f" {c} |" for c in cells)


KAPPAS = (0.0, 0.5, 1.0)


def kappa_section() -> list[str]:
    """Gekf's one departure from the printed equations, measured on the suites: the reach rate
    of each objective_gain_exponent (0 = eq. extended_system as printed) per family.
    """
    from sourceseek.studies.batch import make_specs, run_batch

    out = [
        "## gekf's objective_gain_exponent on the suites",
        "",
        "The paper's design keeps its printed reading where it works; kappa = 0 (eq. "
        "extended_system as printed) is not the default because on the suites it reaches "
        f"less often than 0.5 wherever there is noise. Reach rate, {RUNS} runs per family:",
        "",
        "| suite | family | " + " | ".join(f"kappa = {k:g}" for k in KAPPAS) + " |",
        "|---|---|" + "---|" * len(KAPPAS),
    ]
    for name in builtin_suites():
        for fam, sc in load_suite(name).families.items():
            sets = {f"{k:g}": {"objective_gain_exponent": k} for k in KAPPAS}
            res = run_batch(sc, make_specs(["gekf"], range(RUNS), sets))
            rates = [
                sum(r.metrics.reached for r in res if r.spec.label == f"{k:g}") / RUNS
                for k in KAPPAS
            ]
            print(f"  gekf kappa on {name}/{fam}: " + ", ".join(f"{r:.0%}" for r in rates))
            out.append(f"| {name} | {fam} | " + " | ".join(f"{r:.0%}" for r in rates) + " |")
    return out


SCENARIOS = ("tb3-light", "tb3-light-anywhere", "paper-sim-noisy", "tb3-room", "tb3-map")


def scenario_section() -> list[str]:
    """``robust`` beside ``gekf`` and ``durr`` on the named scenarios the suites leave out: the
    paper's light with the Burger (one start), the same robot started anywhere, and the paper's
    noisy simulation (its residual oscillation, last 10 % of the run, is the paper's figure).
    """
    import numpy as np

    from sourceseek.scenarios.scenario import load_scenario
    from sourceseek.studies.batch import make_specs, run_batch
    from sourceseek.studies.benchmark import family_stats

    out = [
        "## Named scenarios",
        "",
        f"`robust` beside `gekf` and `durr` on scenarios outside the suites, {RUNS} seeds "
        "each (`sourceseek compare SCENARIO -c robust -c gekf -c durr --runs 100`). gekf and "
        "durr run with each scenario's own parameters (found by hand for `tb3-light`); robust "
        "with its defaults. Residual: the largest distance over the last 10 % of the run, "
        "median over the runs.",
        "",
        "| scenario | design | reach | stop | false stop | time to source (s) "
        "| time / bound | residual (m) | final distance (m) | collided | collisions per run "
        "| min clearance (m) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    designs = ["robust", "gekf", "durr"]
    for name in SCENARIOS:
        sc = load_scenario(name)
        t0 = time.perf_counter()
        res = run_batch(sc, make_specs(designs, range(RUNS)))
        wall = time.perf_counter() - t0
        for d in designs:
            rs = [r for r in res if r.controller == d]
            st = family_stats(name, d, rs, sc.metric_radius)
            resid = float(np.median([r.metrics.residual_oscillation_m for r in rs]))
            print(
                f"  {name:<18} {d:<7} reach {st.reach_rate:4.0%}  stop {st.stop_rate:4.0%}  "
                f"time {_f(st.median_time_to_source_s, '.1f'):>6} s  residual {resid:.3f} m"
            )
            out.append(
                f"| {name} | {d} | {st.reach_rate:.0%} | {st.stop_rate:.0%} "
                f"| {st.false_stop_rate:.0%} | {_f(st.median_time_to_source_s, '.1f')} "
                f"| {_f(st.median_time_ratio, '.1f')} | {resid:.3f} "
                f"| {st.median_final_distance_m:.3f} |"
                + (_walls_cells(st, redraws=False) if len(sc.built_obstacles()) else " - | - | - |")
            )
        print(f"  {name}: {len(res)} runs in {wall:.1f} s")
    return out


def main() -> None:
    lines = [
        "# Benchmark suites",
        "",
        "Written by `make bench` (`benchmarks/bench_suites.py`): every built-in suite at "
        f"{RUNS} runs per family and design, the same seeds (worlds) for every design. "
        "Reproduce one with `sourceseek benchmark SUITE --runs 100`. Reach: within the "
        "metric radius to the end of the run; false stop: stopped farther than twice the "
        "metric radius from the source; time / bound: time to source over the bound (the "
        "shortest collision-free path from the start to the source over the robot's top "
        "speed: the straight line where there are no obstacles), median over the runs that "
        "reached. Among obstacles: collided, the runs with a contact; collisions per run; the "
        "least clearance between footprint and obstacle (median over the runs); redraws, the "
        "draws of the family's worlds made again (a start or a source in an obstacle, or no "
        "path between them).",
        "",
    ]
    total = 0.0
    for name in builtin_suites():
        su = load_suite(name)
        t0 = time.perf_counter()
        res = run_suite(su, runs=RUNS)
        wall = time.perf_counter() - t0
        total += wall
        n = len(res.stats) * RUNS
        print(f"suite {name}: {n} runs in {wall:.1f} s ({n / wall:.0f} runs/s)")
        walls = any(st.median_min_clearance_m is not None for st in res.stats)
        extra = " collided | collisions per run | min clearance (m) | redraws |" if walls else ""
        lines += [
            f"## {name}",
            "",
            su.description + ".",
            "",
            "| family | design | reach | stop | false stop | time / bound "
            "| time to source (s) | final distance (m) |" + extra,
            "|---|---|---|---|---|---|---|---|" + ("---|---|---|---|" if walls else ""),
        ]
        for st in res.stats:
            print(
                f"  {st.family:<11} {st.design:<7} reach {st.reach_rate:4.0%}  stop "
                f"{st.stop_rate:4.0%}  false stop {st.false_stop_rate:4.0%}  time/bound "
                f"{_f(st.median_time_ratio, '.1f'):>5}  final {st.median_final_distance_m:.3f} m"
            )
            lines.append(
                f"| {st.family} | {st.design} | {st.reach_rate:.0%} | {st.stop_rate:.0%} "
                f"| {st.false_stop_rate:.0%} | {_f(st.median_time_ratio, '.1f')} "
                f"| {_f(st.median_time_to_source_s, '.1f')} "
                f"| {st.median_final_distance_m:.3f} |" + (_walls_cells(st) if walls else "")
            )
        lines += [
            "",
            "Why every draw is solvable: " + _markdown(su.notes),
            "",
            f"{n} runs in {wall:.1f} s on this machine.",
            "",
        ]
    print(f"all suites: {total:.1f} s")
    lines.append(f"All suites: {total:.1f} s wall on the machine that wrote this page.")
    lines += ["", *scenario_section(), "", *kappa_section()]
    DOC.write_text("\n".join(lines) + "\n")
    print(f"written: {DOC.relative_to(DOC.parents[1]).as_posix()}")


if __name__ == "__main__":
    main()
