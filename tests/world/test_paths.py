"""The shortest collision-free path, against hand-computed lengths: a detour round a post, a
door in a wall, a goal walled in.
"""

from __future__ import annotations

import math

from sourceseek.world.obstacles import Obstacles, box, circle, wall
from sourceseek.world.paths import shortest_path_length


def test_no_obstacles_is_the_straight_line():
    assert shortest_path_length(Obstacles(), 0.1, (0.0, 0.0), (3.0, 4.0)) == 5.0


def test_round_a_post_is_the_tangents_and_the_arc():
    post, robot, d = 0.3, 0.1, 1.0
    rho = post + robot  # the centre keeps this far from the post's centre
    exact = 2 * math.sqrt(d * d - rho * rho) + rho * (math.pi - 2 * math.acos(rho / d))
    got = shortest_path_length(Obstacles([circle((0.0, 0.0), post)]), robot, (-d, 0.0), (d, 0.0))
    assert got <= exact  # a lower bound
    assert got >= 0.97 * exact  # and a tight one
    assert got > 2 * d + 0.1  # (well beyond the straight line)


def test_through_a_door_is_the_two_legs_past_its_post():
    # a wall along x = 0 with a door from y = 1 to 2: from (-1, 0) to (1, 0) the centre of a
    # disc of 0.1 m passes the door's lower post (its corner at (0.05, 1)) at 0.1 m
    walls = Obstacles([wall((0.0, -3.0), (0.0, 1.0), 0.1), wall((0.0, 2.0), (0.0, 5.0), 0.1)])
    corner = (0.0, 1.0 + 0.1)
    exact = 2 * math.hypot(1.0, corner[1])  # round the 0.1 m wall's end: within its thickness
    got = shortest_path_length(walls, 0.1, (-1.0, 0.0), (1.0, 0.0))
    assert 0.96 * exact <= got <= exact + 0.1 + 1e-9


def test_a_goal_walled_in_has_no_path():
    cage = Obstacles(
        [
            wall((-1, -1), (1, -1), 0.1),
            wall((1, -1), (1, 1), 0.1),
            wall((1, 1), (-1, 1), 0.1),
            wall((-1, 1), (-1, -1), 0.1),
        ]
    )
    assert shortest_path_length(cage, 0.1, (3.0, 0.0), (0.0, 0.0)) == math.inf
    # and a robot too wide for a gap is walled in by it
    gap = Obstacles([box((0.0, 2.0), (0.2, 3.6)), box((0.0, -2.0), (0.2, 3.6))])  # gap 0.4 m
    assert math.isfinite(shortest_path_length(gap, 0.15, (-1.0, 0.0), (1.0, 0.0)))
    # (round the far ends instead: at least the two legs to y = 3.8 and back, 2 x 3.9 m)
    around = shortest_path_length(gap, 0.25, (-1.0, 0.0), (1.0, 0.0))
    assert 2 * math.hypot(0.9, 3.8) <= around <= 2 * math.hypot(1.0, 4.05) + 0.5
