"""What walls, furniture and the lidar cost (``make bench``).

- One 120 s ``tb3-room`` run with its LDS-01 at 5 Hz against the same run in the same room with
  no obstacles and no lidar, for each design (best of 15 after compilation), kept as a batch
  keeps it (metrics only) and as ``sourceseek run`` keeps it (every signal and scan).
- 100 runs of a 20-obstacle world (the room's 4 walls and 16 pieces of furniture) batched.
"""

from __future__ import annotations

import time

from sourceseek.scenarios.scenario import load_scenario, parse_scenario
from sourceseek.studies.batch import make_specs, run_batch

DURATION = 120.0
DESIGNS = ("robust", "gekf", "durr")


def _best(fn, repeats: int = 15) -> float:
    fn()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def room_cost() -> None:
    room = load_scenario("tb3-room")
    data = room.model_dump(mode="json", exclude_none=True)
    data.pop("obstacles")
    data.pop("lidar")
    bare = parse_scenario(data)
    print(
        f"tb3-room, {DURATION:.0f} s, with its {len(room.built_obstacles())} obstacles and the "
        "LDS-01 (360 beams, 5 Hz) against no obstacles and no lidar:"
    )
    for design in DESIGNS:
        ctrl = room.make_controller(design)
        for keep in (False, True):
            walls = _best(
                lambda c=ctrl, k=keep: room.simulate(c, duration=DURATION, controller_signals=k)
            )
            empty = _best(
                lambda c=ctrl, k=keep: bare.simulate(c, duration=DURATION, controller_signals=k)
            )
            what = "every signal and scan" if keep else "metrics only"
            print(
                f"  {design:<7} {what:<22} {walls * 1e3:6.1f} ms against {empty * 1e3:5.1f} ms: "
                f"{walls / empty:.2f} x"
            )


def clutter_batch() -> None:
    data = load_scenario("tb3-room").model_dump(mode="json", exclude_none=True)
    data["obstacles"] = data["obstacles"][:4]  # the walls
    data["scatter"] = {"count": 16, "area": [0.3, 0.3, 3.7, 2.7], "size": [0.05, 0.3]}
    world = parse_scenario(data).world(0)  # one room with 20 obstacles, used for every run
    assert len(world.built_obstacles()) == 20
    for design in ("robust", "gekf"):
        run_batch(world, make_specs([design], range(2)), duration=DURATION)  # compiled
        t0 = time.perf_counter()
        runs = run_batch(world, make_specs([design], range(100)), duration=DURATION)
        wall = time.perf_counter() - t0
        touched = sum(r.metrics.collisions > 0 for r in runs)
        print(
            f"100 runs of {design} in a 20-obstacle room with the LDS-01 ({DURATION:.0f} s "
            f"each): {wall:.2f} s batched ({100 / wall:.0f} runs/s); {touched} touched furniture"
        )


def main() -> None:
    room_cost()
    clutter_batch()


if __name__ == "__main__":
    main()
