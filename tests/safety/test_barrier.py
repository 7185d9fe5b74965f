"""The barrier filter: hand-computed answers, the sampled-time guarantee checked on the exact held
arc, the robot's limits, the statuses, and bad settings and scans.
"""

import math

import numpy as np
import pytest

from sourceseek.errors import ParameterError
from sourceseek.safety.barrier import (
    BLIND,
    CHANGED,
    FREE,
    STOPPED,
    SafetyFilter,
    SafetyLayer,
)
from sourceseek.world.robots import drive_command

DT, VMAX, WMAX, HALF = 0.1, 0.2, 2.0, 0.08
INC = 0.01  # rad between beams: 628 beams a turn


def _filter(lookahead=0.0, rate=0.5, clearance=0.05, lag=0.0):
    layer = SafetyLayer(clearance=clearance, lookahead=lookahead, rate=rate, margin=0.0)
    cfg = layer.kernel_config(
        radius=0.1,
        mount=(0.0, 0.0),
        range_min=0.05,
        accuracy=0.0,
        scan_period=0.2,
        sample_time=DT,
        max_linear=VMAX,
        max_angular=WMAX,
        half_separation=HALF,
        actuator_lag=lag,
    )
    return SafetyFilter(cfg)


def _scan(f, points, pose=(0.0, 0.0, 0.0), stamp=0.0):
    """A scan from ``pose`` whose only returns are the beams nearest each of ``points``."""
    n = int(2 * math.pi / INC)
    r = np.full(n, np.nan)
    x, y, th = pose
    for px, py in points:
        b = round(((math.atan2(py - y, px - x) - th) % (2 * math.pi)) / INC) % n
        r[b] = math.hypot(px - x, py - y)
    problem = f.take_scan(
        stamp=stamp,
        pose=pose,
        mount=(0.0, 0.0),
        angle_min=0.0,
        increment=INC,
        ranges=r,
        range_min=0.05,
        range_max=3.5,
    )
    assert problem is None
    return r


ARC = 0.5 * DT * DT * VMAX * WMAX  # a held arc's most departure from the straight step
KEEP = 0.1 + 0.05 + ARC  # radius + clearance (no margin for noise)


def test_a_wall_ahead_slows_the_robot_to_what_closes_half_the_gap():
    f = _filter()
    _scan(f, [(0.17, 0.0)])
    h = 0.17 - KEEP - 0.17 * INC / 2  # (the return's own margin: half the gap between beams)
    v, w, status = f.command(0.0, (0.0, 0.0, 0.0), VMAX, 0.0)
    assert status == CHANGED and w == 0.0
    assert v == pytest.approx(0.5 * h / DT, rel=1e-12)  # T v <= gamma h


def test_far_obstacles_pass_the_command_untouched():
    f = _filter(lookahead=0.1)
    _scan(f, [(3.0, 0.0), (0.0, -2.0)])
    assert f.command(0.0, (0.0, 0.0, 0.0), 0.17, -0.3) == (0.17, -0.3, FREE)
    # beyond a wheel's limit, as the driver would take it: unchanged too
    assert f.command(0.0, (0.0, 0.0, 0.0), 0.17, -1.3) == (0.17, -1.3, FREE)


def test_at_the_keep_distance_it_can_back_away_and_turn_but_not_go_on():
    f = _filter()
    _scan(f, [(KEEP, 0.0)])
    assert f.command(0.0, (0.0, 0.0, 0.0), -0.1, 0.0) == (-0.1, 0.0, FREE)
    assert f.command(0.0, (0.0, 0.0, 0.0), 0.0, 1.5) == (0.0, 1.5, FREE)
    v, w, status = f.command(0.0, (0.0, 0.0, 0.0), VMAX, 0.0)
    assert (v, w, status) == (0.0, 0.0, STOPPED)


def test_the_point_ahead_never_wedges_a_turn_the_footprint_allows():
    # walls at the keep distance ahead and on both sides: the point ahead objects to every
    # turn, the footprint (a disc about the axle) to none
    f = _filter(lookahead=0.1)
    _scan(f, [(KEEP, 0.0), (0.0, KEEP), (0.0, -KEEP)])
    v, w, status = f.command(0.0, (0.0, 0.0, 0.0), 0.0, 1.5)
    assert v <= 1e-12 and w == pytest.approx(1.5) and status in (FREE, CHANGED)


def test_a_scan_too_old_or_none_stops_the_robot():
    f = _filter()
    assert f.command(0.0, (0.0, 0.0, 0.0), 0.1, 0.0) == (0.0, 0.0, BLIND)  # no scan yet
    _scan(f, [(3.0, 0.0)], stamp=1.0)
    assert f.command(1.15, (0.0, 0.0, 0.0), 0.1, 0.0)[2] == FREE
    assert f.command(1.25, (0.0, 0.0, 0.0), 0.1, 0.0) == (0.0, 0.0, BLIND)  # 0.25 s > 0.2 s
    assert f.command(0.9, (0.0, 0.0, 0.0), 0.1, 0.0) == (0.0, 0.0, BLIND)  # from the future


def test_a_non_finite_command_or_pose_gives_a_finite_one():
    f = _filter()
    _scan(f, [(0.3, 0.0)])
    for v, w in [(math.nan, 0.0), (math.inf, 1.0), (0.1, -math.inf), (1e300, 1e300)]:
        out = f.command(0.0, (0.0, 0.0, 0.0), v, w)
        assert all(math.isfinite(a) for a in out[:2])
    assert f.command(0.0, (math.nan, 0.0, 0.0), 0.1, 0.0) == (0.0, 0.0, BLIND)


def _arc(pose, v, w, t):
    x, y, th = pose
    if abs(w) < 1e-12:
        return x + v * t * math.cos(th), y + v * t * math.sin(th)
    return (
        x + v / w * (math.sin(th + w * t) - math.sin(th)),
        y - v / w * (math.cos(th + w * t) - math.cos(th)),
    )


@pytest.mark.parametrize("lookahead", [0.0, 0.1])
def test_the_held_command_keeps_the_discrete_barrier_on_the_exact_arc(lookahead):
    """For random returns around a robot clear of them, the command held for one sample on its
    exact arc ends with ``h >= (1 - gamma) h0 - E`` for every return and never dips below
    ``-E`` within the sample (``E = T^2/2 |v| |omega|``, in the keep distance); and it is within
    the speed and wheel limits.
    """
    rng = np.random.default_rng(3)
    gamma = 0.5
    f = _filter(lookahead=lookahead, rate=gamma)
    checked = 0
    for _ in range(400):
        th = rng.uniform(-math.pi, math.pi)
        pts = []
        while len(pts) < rng.integers(1, 8):
            a, d = rng.uniform(0, 2 * math.pi), rng.uniform(KEEP + 0.002, 0.4)
            pts.append((d * math.cos(a), d * math.sin(a)))
        r = _scan(f, pts, pose=(0.0, 0.0, th))
        n = len(r)
        kept = [(i, r[i]) for i in range(n) if np.isfinite(r[i])]
        ends = [(ri * math.cos(th + i * INC), ri * math.sin(th + i * INC)) for i, ri in kept]
        margins = [ri * INC / 2 for _, ri in kept]
        v0, w0 = rng.uniform(-2, 2) * VMAX, rng.uniform(-2, 2) * WMAX
        v, w, status = f.command(0.0, (0.0, 0.0, th), v0, w0)
        if status == FREE:  # passed as asked: the driver limits it, as it would anyway
            assert (v, w) == (v0, w0)
            v, w = drive_command(v, w, 0.033, 2 * HALF, VMAX, WMAX, 0.0)[:2]
        assert abs(v) <= VMAX + 1e-12 and abs(w) <= WMAX + 1e-12
        assert abs(v) + HALF * abs(w) <= VMAX * (1 + 1e-9)
        for (px, py), mg in zip(ends, margins, strict=True):
            h0 = math.hypot(px, py) - KEEP - mg
            if h0 < 0:
                continue
            path = [_arc((0.0, 0.0, th), v, w, t) for t in np.linspace(0, DT, 41)]
            hs = [math.hypot(x - px, y - py) - KEEP - mg for x, y in path]
            e = 0.5 * DT * DT * abs(v * w)
            assert hs[-1] >= (1 - gamma) * h0 - e - 1e-9
            assert min(hs) >= -e - 1e-9
            checked += 1
    assert checked > 400


def test_with_actuator_lag_the_coasting_robot_still_stops_in_time():
    # lagging wheels (tau = 0.3 s) at full speed towards a wall: commanding through the layer
    # every sample, the robot (its speed following the command) never reaches the keep distance
    tau = 0.3
    f = _filter(lag=tau)
    x, v_act = 0.0, VMAX
    beta = math.exp(-DT / tau)
    wall = 0.7
    for k in range(60):
        _scan(f, [(wall - x, 0.0)], stamp=k * DT)  # (the scan from here, in the robot's frame)
        v, _, _ = f.command(k * DT, (0.0, 0.0, 0.0), VMAX, 0.0, moving=(v_act, 0.0))
        x += tau * (1 - beta) * v_act + (DT - tau * (1 - beta)) * v  # exact over the sample
        v_act = v + (v_act - v) * beta
        assert wall - x >= KEEP - 1e-9
    assert wall - x < KEEP + 0.05  # and it did not stop far short


def test_settings_out_of_range_name_the_key():
    for kwargs, key in [
        ({"clearance": -0.1}, "clearance"),
        ({"clearance": math.nan}, "clearance"),
        ({"rate": 0.0}, "rate"),
        ({"lookahead": 5.0}, "lookahead"),
        ({"scan_timeout": -1}, "scan_timeout"),
        ({"margin": "a"}, "margin"),
    ]:
        with pytest.raises(ParameterError, match=f"invalid {key}"):
            SafetyLayer(**kwargs)


def test_a_clearance_the_lidar_cannot_see_is_refused_with_the_least_one():
    layer = SafetyLayer(clearance=0.05)
    with pytest.raises(ParameterError, match=r"at least 0\.092 m"):
        layer.resolved(0.1, (-0.032, 0.0), 0.16, 0.01)
    assert SafetyLayer().resolved(0.1, (-0.032, 0.0), 0.16, 0.01)[0] == pytest.approx(0.102)
    assert SafetyLayer().resolved(0.124, (-0.032, 0.0), 0.12, 0.015)[0] == 0.05


def test_a_scan_timeout_shorter_than_the_lidar_period_is_refused():
    with pytest.raises(ParameterError, match="lidar's period"):
        SafetyLayer(scan_timeout=0.1).kernel_config(
            radius=0.1,
            mount=(0.0, 0.0),
            range_min=0.1,
            accuracy=0.0,
            scan_period=0.2,
            sample_time=0.1,
            max_linear=0.2,
            max_angular=2.0,
            half_separation=0.08,
        )


@pytest.mark.parametrize(
    "change, why",
    [
        ({"ranges": [1.0, 1.0, 1.0], "increment": 2 * math.pi / 3}, "apart"),
        ({"ranges": [math.nan] * 360}, "no beam has a return"),
        ({"ranges": [0.0] * 360}, "no beam has a return"),
        ({"angle_min": math.nan}, "non-finite"),
        ({"ranges": [1.0] * 720}, "not one turn"),
    ],
)
def test_a_scan_that_cannot_be_trusted_is_refused_and_the_old_one_ages(change, why):
    f = _filter()
    _scan(f, [(3.0, 0.0)])
    scan = {
        "stamp": 0.1,
        "pose": (0.0, 0.0, 0.0),
        "mount": (0.0, 0.0),
        "angle_min": 0.0,
        "increment": math.radians(1.0),
        "ranges": [2.0] * 360,
        "range_min": 0.12,
        "range_max": 3.5,
    }
    assert f.take_scan(**scan) is None
    problem = f.take_scan(**{**scan, **change, "stamp": 0.2})
    assert problem is not None and why in problem
    assert f.command(0.25, (0.0, 0.0, 0.0), 0.1, 0.0)[2] == FREE  # the scan of 0.1 s holds
    assert f.command(0.35, (0.0, 0.0, 0.0), 0.1, 0.0)[2] == BLIND  # and ages out


def test_the_python_source_gives_the_compiled_answers():
    # the kernel's own Python (what coverage sees; numba compiles the same lines), with lag
    from sourceseek.safety.barrier import _place_returns, safe_command

    rng = np.random.default_rng(11)
    for lag in (0.0, 0.3):
        f = _filter(lookahead=0.05, lag=lag)
        for _ in range(30):
            pts = [tuple(rng.uniform(-0.4, 0.4, size=2)) for _ in range(4)]
            pts = [p for p in pts if math.hypot(*p) > 0.05] or [(0.3, 0.0)]
            _scan(f, pts)
            args = (0.0, 0.0, 0.0, 0.0, rng.uniform(-0.2, 0.2), 0.0)  # t, pose, moving
            cmd = (rng.uniform(-0.3, 0.3), rng.uniform(-3, 3))
            compiled = safe_command(f.config, 0, f.scan, f.guard.copy(), *args, *cmd)
            guard = f.guard.copy()
            guard[0] = math.nan  # placed again, by the Python source
            assert _place_returns.py_func(f.scan, guard) >= 1
            python = safe_command.py_func(f.config, 0, f.scan, guard, *args, *cmd)
            assert python[2] == compiled[2]
            assert python[:2] == pytest.approx(compiled[:2], abs=1e-12)
