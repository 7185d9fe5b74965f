"""The controller node's timing policy: which reading steps the design at what time, and when a
sample that did not come is stepped as a dropout. No ROS 2 here: readings, poses, ticks and
times come in as plain numbers, steps and safety stops go out through a :class:`TimingSink`, so
a test drives it on a clock of its own (the node, :mod:`sourceseek.ros.seek_node`, only wires it
to topics and timers).

Two clocks for the design (``tick``):

``reading``
    One step per reading, at the reading's time: its stamp carried onto the node's clock by
    the offset between the two (re-anchored when the stamps jump against the arrivals by more
    than the measurement timeout, never back past the next sample), or its arrival. A reading
    within half a sensor period before its sample is due counts for it; one earlier falls
    between samples (a faster sensor: skipped) or came after its sample was stepped as a
    dropout (late). A gap seen when the next reading comes is filled with dropout steps first;
    a sample overdue by ``wait_fraction`` is stepped as a dropout by the supervision. With a
    pose topic a reading waits up to ``wait_fraction`` of a sample for its pose while poses come
    with the readings.
``timer``
    One step per tick at the sample time, with the reading that came since the last step,
    waiting up to ``wait_fraction`` of a sample for it; none by then: a dropout.

``tick = "auto"`` with an unstamped sensor starts on the timer and hands the clock to the
readings once their first intervals are steady at the sample time.
"""

from __future__ import annotations

import math
import statistics
from collections import deque
from typing import Protocol

import numpy as np

from .config import SeekConfig

STEADY_READINGS = 10  # intervals that decide whether an unstamped sensor can clock the design
RATE_WINDOW = 50  # intervals the reading rate is judged over


class TimingSink(Protocol):
    """What the timing policy asks of the node."""

    def step(self, t: float, value: float | None, wall: float, first: bool) -> None:
        """Step the design at node time ``t`` with ``value`` (None: a dropout), received at
        ``wall`` (perf_counter); ``first``: the run's first step (reset the design first).
        """

    def safe_stop(self, reason: str) -> None:
        """Stop the robot and say why."""

    def resume(self) -> None:
        """Valid data again after a safety stop."""

    def note(self, text: str, warn: bool = True) -> None:
        """Log ``text`` (a warning, or information)."""

    def due(self, kind: str) -> bool:
        """Whether a repeated warning of ``kind`` is due now."""

    def retimed(self) -> None:
        """The design's clock changed (``tick``): the node replaces its timer."""


class StepTiming:
    """The timing of one node's design steps (see the module docstring).

    ``config`` is the node's (replaced when parameters change live); ``tick`` is ``reading``,
    ``timer`` or ``auto``; ``stamped``: the sensor's messages carry a header stamp.
    """

    # a run's state, set by new_run
    t_start: float | None
    pending: float | None
    last_tick: float | None
    reading: float
    reading_wall: float
    fresh_reading: bool
    fresh_pose: bool
    last_valid: float | None
    last_pose: float | None
    first_wait: bool
    last_step_t: float | None
    held: tuple[float, float, float] | None
    pose_follows: bool
    stamp_offset: float | None
    last_rt: float | None
    last_raw: float | None
    last_dropout: bool
    arrivals: list[float]
    rate_warned: bool

    def __init__(self, config: SeekConfig, dt: float, sink: TimingSink, stamped: bool) -> None:
        self.config = config
        self.dt = dt
        self.sink = sink
        self.tick = config.tick if config.tick != "auto" else ("reading" if stamped else "timer")
        self.deciding = config.tick == "auto" and not stamped
        self.enabled = config.start_enabled
        # counters over the node's life (diagnostics)
        self.readings = 0  # valid readings received
        self.late_readings = 0  # readings whose sample was already stepped as a dropout
        self.skipped_readings = 0  # a faster sensor's readings between samples
        self.late_ticks = 0
        self.jitter_events = 0
        self.raw_intervals: deque[float] = deque(maxlen=RATE_WINDOW)
        self.intervals: deque[float] = deque(maxlen=RATE_WINDOW)
        self.period = dt  # the sensor's, until measured
        self.n_raw = 0  # intervals measured
        self.fast_noted = False
        self.reading_wall = math.nan  # perf_counter at the latest reading's receipt
        self.new_run()

    @property
    def has_pose(self) -> bool:
        return self.config.pose.topic is not None

    def new_run(self) -> None:
        """No run yet (or forget the last one): the next reading (and pose) start the design
        afresh.
        """
        self.t_start = None  # node time of the run's first step
        self.pending = None  # a tick waiting for its reading
        self.last_tick = None
        self.reading = math.nan  # latest reading (scaled), NaN if non-finite
        self.fresh_reading = self.fresh_pose = False
        self.last_valid = None  # node time of the last finite reading
        self.last_pose = None
        self.first_wait = True
        self.last_step_t = None  # node time of the last step (reading-driven: of its reading)
        self.held = None  # reading-driven: (value, wall, time) of a reading awaiting its pose
        self.pose_follows = True  # poses have come with every reading so far
        self.stamp_offset = None  # node clock - the readings' stamps
        self.last_rt = None
        self.last_raw = None  # the time of the last reading, stepped or not
        self.last_dropout = False  # the last step was a dropout
        self.arrivals = []  # tick auto, unstamped: the first readings' arrivals
        self.rate_warned = False

    def disable(self) -> None:
        """No more steps until enabled again; nothing waiting is stepped."""
        self.enabled = False
        self.pending = self.held = None

    # -- inputs ----------
    def on_reading(self, value: float, wall: float, stamp_ns: int | None, now: float) -> None:
        """A reading (scaled; non-finite: a safety stop) received at ``wall`` (perf_counter),
        stamped ``stamp_ns`` (None: unstamped), at node time ``now``.
        """
        self.reading, self.reading_wall = value, wall
        if not math.isfinite(value):
            self.fresh_reading = False
            self.pending = self.held = None
            self.sink.safe_stop(
                f"non-finite measurement ({value!r}) on "
                f"{self.config.measurement.topic}: robot stopped until valid "
                "readings return"
            )
            return
        self.last_valid = now
        self.readings += 1
        if self.tick == "reading":
            self._on_reading(value, wall, self.reading_time(stamp_ns, now), now)
            return
        self.fresh_reading = True
        self._maybe_resolve_pending(now)
        if self.deciding and self._decide_tick(now) and self.fresh_reading:
            self.fresh_reading = False  # (not yet stepped by a tick: now by its arrival)
            self._on_reading(value, wall, now, now)

    def on_pose(self, now: float, is_reading: bool = False) -> None:
        """A valid pose (the node keeps the pose itself) at node time ``now``. ``is_reading``:
        the pose is the measurement (an objective field), whose reading comes next through
        :meth:`on_reading`, so the pose steps nothing by itself.
        """
        self.fresh_pose = True
        self.last_pose = now
        if is_reading:
            return
        if self.held is not None:
            self._step_held(now)
        else:
            self._maybe_resolve_pending(now)

    # -- timer-driven ----------
    def _ready(self) -> bool:
        return self.fresh_reading and (not self.has_pose or self.fresh_pose)

    def _maybe_resolve_pending(self, now: float) -> None:
        if self.pending is None or not self._ready() or not self.enabled:
            return
        if now - self.pending <= self.config.wait_fraction * self.dt:
            t, self.pending = self.pending, None
            self._step(t)

    def on_tick(self, now: float) -> None:
        """The timer's tick at node time ``now`` (timer-driven)."""
        if self.last_tick is not None and now - self.last_tick > 1.5 * self.dt:
            # the executor fell behind (an overloaded computer): samples were skipped
            self.late_ticks += 1
            if self.sink.due("late ticks"):
                self.sink.note(
                    f"tick {now - self.last_tick:.3f} s after the last one (sample "
                    f"time {self.dt:g} s): the node is falling behind; "
                    f"{self.late_ticks} late ticks so far"
                )
        self.last_tick = now
        if self.pending is not None:
            # Last tick's reading did not come within the wait: that step is a dropout, and a
            # reading that came after the wait belongs to this tick, not that one.
            t, self.pending = self.pending, None
            fresh, self.fresh_reading = self.fresh_reading, False
            self._step(t)
            self.fresh_reading = fresh
        if not self.enabled:
            return
        reason = self.unsafe(now)
        if reason is not None and self.t_start is None and self.first_wait:
            # A run's first tick waits for its data like any tick (in lock-step the first
            # reading and pose may arrive just after the clock); a stop comes at the next.
            self.first_wait = False
            self.pending = now
            return
        if reason is not None:
            self.sink.safe_stop(reason)
            return
        self.sink.resume()
        if self._ready() or self.config.wait_fraction == 0.0:
            self._step(now)
        else:
            self.pending = now

    # -- reading-driven ----------
    def reading_time(self, stamp_ns: int | None, now: float) -> float:
        """The reading's time on the node's clock: its stamp, carried over by the offset between
        the two clocks (the sensor's need not be the node's), or its arrival without a stamp or
        when the stamps jump against the arrivals by more than the measurement timeout.
        """
        if stamp_ns is None:
            return now
        stamp = stamp_ns * 1e-9
        if self.stamp_offset is None or abs(stamp + self.stamp_offset - now) > (
            self.config.measurement_timeout
        ):
            if self.stamp_offset is not None and self.sink.due("stamps"):
                self.sink.note(
                    f"reading stamps jumped by {stamp + self.stamp_offset - now:+.3f} s against "
                    "their arrival: timed by arrival from here"
                )
            # (no earlier than the next sample: the design's clock never runs back)
            after = self.last_rt + self.dt if self.last_rt is not None else now
            self.stamp_offset = max(now, after) - stamp
        return stamp + self.stamp_offset

    def _on_reading(self, value: float, wall: float, rt: float, now: float) -> None:
        period = self._sensor_period(rt)
        last = self.last_step_t
        # the next sample is due a sample time after the last step: a reading counts for it
        # from half a sensor period before (half a sample for a sensor at the sample time)
        if last is not None and rt < last + self.dt - 0.5 * min(period, self.dt):
            if self.last_dropout:  # its sample was stepped as a dropout: it came too late
                self.late_readings += 1
            else:  # a sensor faster than the sample time: this one falls between samples
                self.skipped_readings += 1
            return
        if period < 0.75 * self.dt and not self.fast_noted:
            self.fast_noted = True
            self.sink.note(
                f"readings come every {period:.4f} s, faster than the sample time "
                f"({self.dt:g} s): each step takes the first reading at its time",
                warn=False,
            )
        self._check_interval(rt, decimating=period < 0.75 * self.dt)
        self.held = (value, wall, rt)
        if self.pose_follows and self.has_pose and not self.fresh_pose:
            return  # the pose of this sample is on its way: on_pose or on_supervise steps
        self._step_held(now)

    def _step_held(self, now: float) -> None:
        """Step the held reading (with the latest pose), after any samples it missed."""
        if self.held is None:
            return
        value, wall, rt = self.held
        self.held = None
        if not self.enabled:
            return
        reason = self.unsafe(now)
        if reason is not None:
            self.sink.safe_stop(reason)
            return
        self.sink.resume()
        last = self.last_step_t
        if last is not None and rt - last <= self.config.measurement_timeout:
            # samples that never came: dropout steps first, so the design's clock stays right
            missing = round((rt - last) / self.dt) - 1
            for k in range(1, max(0, missing) + 1):
                self.fresh_reading = False
                self._step(last + k * self.dt)
        self.reading, self.reading_wall, self.fresh_reading = value, wall, True
        self._step(rt)

    def _sensor_period(self, rt: float) -> float:
        """The sensor's own period: the median interval of its recent readings (every one,
        stepped or not), the sample time until there are a few.
        """
        last, self.last_raw = self.last_raw, rt
        if last is not None and 0.0 < rt - last <= 1.5 * self.dt:
            self.raw_intervals.append(rt - last)
            self.n_raw += 1
            # (the median at the third interval, then every tenth: it is on the path from
            # reading to Twist, and a sensor's period does not change by the reading)
            if self.n_raw == 3 or self.n_raw % 10 == 0:
                self.period = statistics.median(self.raw_intervals)
        return self.period

    def _check_interval(self, rt: float, decimating: bool = False) -> None:
        last, self.last_rt = self.last_rt, rt
        if last is None:
            return
        gap = rt - last
        if gap > 1.5 * self.dt:
            return  # missing readings, not jitter
        self.intervals.append(gap)
        tolerance = self.config.jitter_tolerance
        # (a faster sensor's steps lie a sample apart to within its period: not jitter)
        if not decimating and abs(gap - self.dt) > tolerance * self.dt:
            self.jitter_events += 1
            if self.sink.due("jitter"):
                self.sink.note(
                    f"readings {gap * 1e3:.1f} ms apart against a sample time of "
                    f"{self.dt * 1e3:g} ms (jitter beyond {tolerance:.0%}; "
                    f"{self.jitter_events} so far)"
                )
        if len(self.intervals) == RATE_WINDOW and not self.rate_warned:
            period = statistics.median(self.intervals)
            if abs(period - self.dt) > 0.1 * self.dt:
                self.rate_warned = True
                self.sink.note(
                    f"readings come every {period:.4f} s but design.sample_time is {self.dt:g} "
                    "s: the design's filters assume its sample time; set design.sample_time "
                    "to the sensor's period"
                )

    def _decide_tick(self, now: float) -> bool:
        """``tick: auto`` with an unstamped sensor: once its first intervals are known, let it
        clock the design if they are steady and near the sample time, else keep the timer.
        True when the readings take over.
        """
        self.arrivals.append(now)
        if len(self.arrivals) <= STEADY_READINGS:
            return False
        self.deciding = False
        gaps = np.diff(self.arrivals)
        tol = self.config.jitter_tolerance * self.dt
        if abs(float(np.median(gaps)) - self.dt) <= tol and np.all(
            np.abs(gaps - self.dt) <= 2 * tol
        ):
            self.tick = "reading"
            self.sink.retimed()
            self.pending = None
            self.last_rt = self.last_step_t
            self.sink.note(
                "readings arrive steadily at the sample time: each now steps the design", warn=False
            )
            return True
        self.sink.note(
            f"readings arrive every {float(np.median(gaps)):.3f} s (sample time {self.dt:g} "
            "s), not steadily at the sample time: the design keeps its timer",
            warn=False,
        )
        return False

    def on_supervise(self, now: float) -> None:
        """Reading-driven, twice a sample: step a held reading whose pose did not come, step a
        dropout for a reading that did not, stop the robot when the data stops.
        """
        if not self.enabled:
            return
        wait = self.config.wait_fraction * self.dt
        if self.held is not None and now - self.held[2] > wait:
            if self.pose_follows and self.has_pose:
                self.pose_follows = False
                self.sink.note(
                    "no pose came with a reading: poses are not in step with the readings, so "
                    "each step takes the latest pose",
                    warn=False,
                )
            self._step_held(now)
            return
        reason = self.unsafe(now)
        if reason is not None:
            if self.t_start is not None or self.last_valid is not None or not self.first_wait:
                self.sink.safe_stop(reason)
            self.first_wait = False
            return
        last = self.last_step_t
        if last is not None and self.held is None and now > last + self.dt + wait:
            self.fresh_reading = False  # the reading is late: a dropout, the design predicts
            self._step(last + self.dt)

    # -- safety and the step ----------
    def unsafe(self, now: float) -> str | None:
        """Why the robot must not move now (no data, stale data), or None."""
        timeout = self.config.measurement_timeout
        if not math.isfinite(self.reading) and self.last_valid is not None:
            return "the last measurement was not finite: robot stopped"
        if self.last_valid is None:
            return "waiting for the first measurement: robot stopped"
        if now - self.last_valid > timeout:
            return (
                f"no valid measurement for {now - self.last_valid:.2f} s (timeout "
                f"{timeout:g} s): robot stopped until readings return"
            )
        if self.has_pose and (self.last_pose is None or now - self.last_pose > timeout):
            return f"no pose on {self.config.pose.topic} within {timeout:g} s: robot stopped"
        return None

    def _step(self, t: float) -> None:
        """One controller sample at node time ``t``, with this sample's reading if it came."""
        value = self.reading if self.fresh_reading else None
        wall = self.reading_wall if self.fresh_reading else math.nan
        first = False
        if self.t_start is None:
            if value is None:
                return  # a run starts on its first reading
            self.t_start = t
            first = True
        self.fresh_reading = self.fresh_pose = False
        self.last_step_t = t
        self.last_dropout = value is None
        self.sink.step(t, value, wall, first)
