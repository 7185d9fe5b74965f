"""The controller node's timing policy on a clock the test drives: no rclpy, no node, no spin.
Readings, poses, ticks and the supervision come in at chosen times; the steps, dropouts and
safety stops that go out are checked exactly.
"""

from __future__ import annotations

import math

import pytest

from sourceseek.ros.config import parse_seek_config
from sourceseek.ros.timing import STEADY_READINGS, StepTiming

DT = 0.1


class Sink:
    """Records what the policy asks of the node."""

    def __init__(self) -> None:
        self.steps: list[tuple[float, float | None, bool]] = []
        self.stops: list[str] = []
        self.notes: list[str] = []
        self.resumed = 0
        self.retimes = 0

    def step(self, t, value, wall, first):
        self.steps.append((round(t, 9), value, first))

    def safe_stop(self, reason):
        self.stops.append(reason)

    def resume(self):
        self.resumed += 1

    def note(self, text, warn=True):
        self.notes.append(text)

    def due(self, kind):
        return True

    def retimed(self):
        self.retimes += 1


def timing(tick="reading", stamped=True, pose=None, **settings):
    cfg = parse_seek_config(
        {
            "design": {"name": "gekf", "sample_time": DT, "dither_frequency": 4.0},
            "tick": tick,
            "pose": {"topic": pose},
            "measurement_timeout": 0.5,
            "wait_fraction": 0.5,
            **settings,
        }
    )
    sink = Sink()
    return StepTiming(cfg, DT, sink, stamped), sink


def ns(t: float) -> int:
    return round(t * 1e9)


def test_each_reading_steps_at_its_stamp_carried_onto_the_node_clock():
    tm, sink = timing()
    # the sensor's clock is 1000 s ahead of the node's; readings arrive 3 ms after their stamp
    for k in range(4):
        tm.on_reading(float(k), 0.0, ns(1000.0 + k * DT), k * DT + 0.003)
    assert sink.steps == [(0.003, 0.0, True), (0.103, 1.0, False), (0.203, 2.0, False),
                          (0.303, 3.0, False)]  # fmt: skip
    assert tm.t_start == pytest.approx(0.003) and tm.readings == 4


def test_a_gap_is_filled_with_dropout_steps_before_the_reading():
    tm, sink = timing()
    tm.on_reading(1.0, 0.0, None, 0.0)
    tm.on_reading(2.0, 0.0, None, 0.4)  # samples 0.1, 0.2, 0.3 never came
    assert sink.steps == [(0.0, 1.0, True), (0.1, None, False), (0.2, None, False),
                          (0.3, None, False), (0.4, 2.0, False)]  # fmt: skip


def test_an_overdue_sample_is_a_dropout_and_its_reading_when_it_comes_is_late():
    tm, sink = timing()
    tm.on_reading(1.0, 0.0, ns(0.0), 0.0)
    tm.on_supervise(0.1)  # not overdue yet (wait: half a sample)
    tm.on_supervise(0.16)
    assert sink.steps[-1] == (0.1, None, False)
    tm.on_reading(2.0, 0.0, ns(0.1), 0.17)  # the reading stamped 0.1, after its dropout
    assert tm.late_readings == 1 and len(sink.steps) == 2
    tm.on_reading(3.0, 0.0, ns(0.2), 0.2)  # the next is on time
    assert sink.steps[-1] == (0.2, 3.0, False) and tm.late_readings == 1


def test_a_faster_sensor_steps_once_a_sample_with_the_first_reading_at_its_time():
    tm, sink = timing()
    for k in range(31):  # 100 Hz into a 10 Hz design
        tm.on_reading(float(k), 0.0, None, k * 0.01)
    assert [s[0] for s in sink.steps] == pytest.approx([0.0, 0.1, 0.2, 0.3])
    assert [s[1] for s in sink.steps] == [0.0, 10.0, 20.0, 30.0]
    assert tm.skipped_readings == 27 and tm.late_readings == 0
    assert any("faster than the sample time" in n for n in sink.notes)


def test_stamps_that_jump_are_re_anchored_never_back_past_the_next_sample():
    tm, sink = timing()
    tm.on_reading(1.0, 0.0, ns(50.0), 0.0)
    tm.on_reading(2.0, 0.0, ns(50.1), 0.1)
    tm.on_reading(3.0, 0.0, ns(1049.2), 0.2)  # the sensor's clock jumps by 999 s
    assert sink.steps[-1] == (0.2, 3.0, False)
    assert any("stamps jumped by +999.000 s" in n for n in sink.notes)
    tm.on_reading(4.0, 0.0, ns(1049.3), 0.3)  # and is followed from its new offset
    assert sink.steps[-1] == (0.3, 4.0, False)
    tm2, sink2 = timing()
    tm2.on_reading(1.0, 0.0, ns(50.0), 0.0)
    tm2.on_reading(2.0, 0.0, ns(40.0), 0.05)  # a jump back, arriving early
    assert sink2.steps[-1][0] == pytest.approx(0.1)  # not before the next sample


def test_jitter_and_a_wrong_sample_time_are_warned_about():
    tm, sink = timing()
    t = 0.0
    for k in range(60):
        t += 0.06 if k == 5 else 0.12  # one 60 ms interval, and a sensor at 8.3 Hz
        tm.on_reading(1.0, 0.0, None, t)
    assert tm.jitter_events >= 1
    assert any("60.0 ms apart against a sample time of 100 ms" in n for n in sink.notes)
    assert any("set design.sample_time to the sensor's period" in n for n in sink.notes)


def test_a_reading_waits_for_its_pose_while_poses_come_with_the_readings():
    tm, sink = timing(pose="/odom")
    tm.on_reading(1.0, 0.0, None, 0.0)
    assert sink.steps == [] and tm.held is not None  # held for its pose
    tm.on_pose(0.002)
    assert sink.steps == [(0.0, 1.0, True)]
    tm.on_reading(2.0, 0.0, None, 0.1)
    tm.on_supervise(0.16)  # no pose within the wait: stepped with the latest pose
    assert sink.steps[-1] == (0.1, 2.0, False) and not tm.pose_follows
    tm.on_reading(3.0, 0.0, None, 0.2)  # from here a reading does not wait
    assert sink.steps[-1] == (0.2, 3.0, False)


def test_no_data_is_a_safety_stop_and_data_again_resumes():
    tm, sink = timing()
    tm.on_supervise(0.05)  # the first wait: no stop before any reading could come
    assert sink.stops == []
    tm.on_supervise(0.1)
    assert sink.stops == ["waiting for the first measurement: robot stopped"]
    tm.on_reading(1.0, 0.0, None, 0.2)
    assert sink.steps == [(0.2, 1.0, True)] and sink.resumed == 1
    tm.on_supervise(0.8)
    assert "no valid measurement for 0.60 s (timeout 0.5 s)" in sink.stops[-1]
    tm.on_reading(math.nan, 0.0, None, 0.85)
    assert "non-finite measurement (nan)" in sink.stops[-1]
    assert tm.unsafe(0.86) == "the last measurement was not finite: robot stopped"


def test_timer_ticks_take_the_reading_that_came_or_wait_for_it_or_step_a_dropout():
    tm, sink = timing(tick="timer", stamped=False)
    tm.on_reading(1.0, 0.0, None, -0.01)
    tm.on_tick(0.0)  # a reading came since the last step: stepped at once
    assert sink.steps == [(0.0, 1.0, True)]
    tm.on_tick(0.1)  # none yet: the tick waits for it
    assert tm.pending == pytest.approx(0.1)
    tm.on_reading(2.0, 0.0, None, 0.13)  # within the wait: stepped at the tick's time
    assert sink.steps[-1] == (0.1, 2.0, False)
    tm.on_tick(0.2)
    tm.on_reading(3.0, 0.0, None, 0.27)  # after the wait: kept for the next tick
    tm.on_tick(0.3)  # the 0.2 tick is a dropout, the reading belongs to 0.3
    assert sink.steps[-2:] == [(0.2, None, False), (0.3, 3.0, False)]


def test_a_late_tick_is_counted():
    tm, sink = timing(tick="timer", stamped=False)
    tm.on_reading(1.0, 0.0, None, 0.0)
    tm.on_tick(0.0)
    tm.on_reading(1.0, 0.0, None, 0.25)
    tm.on_tick(0.3)
    assert tm.late_ticks == 1 and any("falling behind" in n for n in sink.notes)


def test_auto_hands_the_clock_to_steady_unstamped_readings():
    tm, sink = timing(tick="auto", stamped=False)
    assert tm.tick == "timer" and tm.deciding
    for k in range(STEADY_READINGS + 1):
        tm.on_tick(k * DT)
        tm.on_reading(float(k), 0.0, None, k * DT + 0.001)
    assert tm.tick == "reading" and not tm.deciding and sink.retimes == 1
    tm.on_reading(99.0, 0.0, None, (STEADY_READINGS + 1) * DT + 0.001)
    assert sink.steps[-1] == (pytest.approx((STEADY_READINGS + 1) * DT + 0.001), 99.0, False)


def test_auto_keeps_the_timer_for_an_unsteady_sensor():
    tm, sink = timing(tick="auto", stamped=False)
    for k in range(STEADY_READINGS + 1):
        tm.on_reading(float(k), 0.0, None, k * 0.25)
    assert tm.tick == "timer" and not tm.deciding and sink.retimes == 0


def test_disabled_nothing_steps_and_a_new_run_starts_afresh():
    tm, sink = timing()
    tm.on_reading(1.0, 0.0, None, 0.0)
    tm.disable()
    tm.on_reading(2.0, 0.0, None, 0.1)
    tm.on_supervise(0.3)
    assert sink.steps == [(0.0, 1.0, True)]
    tm.enabled = True
    tm.new_run()
    tm.on_reading(3.0, 0.0, None, 5.0)
    assert sink.steps[-1] == (5.0, 3.0, True) and tm.t_start == 5.0
