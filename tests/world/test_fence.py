"""The workspace fence: it holds a robot inside on a field whose source lies outside it, in the
simulator (every design) and in the controller's kernel; bad fences fail at construction.
"""

import math

import pytest

from sourceseek.errors import ParameterError, SourceseekError
from sourceseek.scenarios.scenario import FenceConfig, load_scenario, parse_scenario
from sourceseek.world.fence import Fence

BOX = [1.0, 0.5, 2.5, 2.0]  # tb3-light's start (1.3, 0.85) inside, its light (0.6, 0.4) outside
SLACK = 0.02  # m: the wheels' lag carries the robot on for a moment after a command changes


def test_inside_by_hand():
    f = Fence([(0, 0), (2, 0), (2, 1), (0, 1)])
    assert f.contains(1.0, 0.5) and not f.contains(2.1, 0.5) and not f.contains(1.0, -0.01)
    tri = Fence([(0, 0), (2, 0), (0, 2)])
    assert tri.contains(0.5, 0.5) and not tri.contains(1.5, 1.5)


def test_a_command_that_would_leave_is_turned_back_or_stopped():
    f = Fence(box=[0, 0, 1, 1])
    # at (0.95, 0.5) heading +x at 1 m/s, 0.1 s ahead is outside
    v, w, hit = f.command(0.95, 0.5, 0.0, 1.0, 0.3, 0.1)
    assert hit and v == 0.0 and w == pytest.approx(1.0)  # turns (left: +pi towards the centre)
    assert f.command(0.5, 0.5, 0.0, 1.0, 0.3, 0.1) == (1.0, 0.3, False)  # stays inside
    stop = Fence(box=[0, 0, 1, 1], action="stop")
    assert stop.command(0.95, 0.5, 0.0, 1.0, 0.3, 0.1) == (0.0, 0.0, True)
    # outside, facing the inside: drive in
    v, w, hit = f.command(1.2, 0.5, math.pi, 0.5, 0.0, 0.1)
    assert hit and v == 0.5 and w == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("action", ["turn", "stop"])
@pytest.mark.parametrize("design", ["gekf", "durr", "robust"])
def test_the_fence_holds_the_robot_inside_while_the_source_lies_outside(design, action):
    free = load_scenario("tb3-light")
    fenced = free.model_copy(update={"fence": FenceConfig(box=BOX, action=action)})
    run = fenced.simulate(fenced.make_controller(design), seed=0)
    x, y = run["x"], run["y"]
    assert x.min() >= BOX[0] - SLACK and y.min() >= BOX[1] - SLACK
    assert x.max() <= BOX[2] + SLACK and y.max() <= BOX[3] + SLACK
    assert run["fence"][-1] > 0  # it had to act
    unfenced = free.simulate(free.make_controller(design), seed=0)
    assert unfenced["x"].min() < BOX[0] - 0.3 and unfenced["fence"][-1] == 0


def test_a_fence_in_a_scenario_file_and_its_errors():
    data = load_scenario("tb3-light").model_dump(mode="json", exclude_none=True)
    sc = parse_scenario({**data, "fence": {"polygon": [[1, 0.5], [2.5, 0.5], [2, 2]]}})
    assert sc.fence is not None and sc.fence.build().contains(1.8, 1.0)
    for bad, says in (
        ({"box": [1, 1, 0, 2]}, "xmin < xmax"),
        ({"polygon": [[0, 0], [1, 1]]}, "3 to 16 vertices"),
        ({"polygon": [[0, 0], [1, 1], [2, 2]]}, "area"),
        ({"box": [0, 0, 1, 1], "polygon": [[0, 0], [1, 0], [0, 1]]}, "either a polygon or a box"),
        ({"box": [0, 0, 1, 1], "turn_rate": 0}, "turn_rate"),
    ):
        with pytest.raises(SourceseekError) as exc:  # at load, naming the key
            parse_scenario({**data, "fence": bad})
        assert says in str(exc.value) and "fence" in str(exc.value)


def test_the_continuous_clock_refuses_a_fence():
    sc = load_scenario("paper-sim")
    fenced = sc.model_copy(update={"fence": FenceConfig(box=[0, 0, 3, 3])})
    with pytest.raises(ParameterError, match="sampled clock"):
        fenced.simulate(fenced.make_controller("gekf"), duration=1.0)
