"""The controller node: the same :class:`~sourceseek.designs.base.Controller` the simulator
runs, reading a sensor topic and publishing ``/cmd_vel``; every setting is a ROS 2 parameter
(:mod:`sourceseek.ros.params`), and the gains and limits may be set during a run.

Two clocks for the design (``tick``):

``reading`` (the default for a stamped reading, or one arriving at a steady rate near the
sample time)
    One step per reading, as it arrives, at the reading's time (its header stamp, else its
    arrival on the node's clock): the Twist leaves within the step's own time of the reading.
    The interval between readings is checked against the design's sample time (a warning beyond
    ``jitter_tolerance``); a reading that does not come within ``1 + wait_fraction`` samples is a
    dropout step (the design predicts and its command continues), and a gap seen only when the
    next reading comes is filled with dropout steps first; a sensor faster than the sample time
    steps the design once a sample, with the first reading at its time. With a pose topic, a
    reading waits up to ``wait_fraction`` of a sample for a pose newer than the last step's, as
    long as poses have come with every reading (a simulator in lock-step publishes both); once
    one does not, each step takes the latest pose (odometry at its own rate).
``timer``
    One step per tick of a timer at the sample time (sim time honoured). A tick uses the reading
    that arrived since the last step; if none has arrived yet it waits up to ``wait_fraction``
    of a sample (so a sensor in any phase is used in the sample it belongs to, and a simulator
    in lock-step with the clock gives the same run as the plain simulator). With no reading by
    the next tick, that step is a dropout. For sensors slower than the control rate.

Safety: no valid reading (or, with a pose topic, no pose) for ``measurement_timeout`` seconds, or
a non-finite reading, stops the robot (zero Twist every tick, a warning), and the controller is
frozen until data returns; every command is clamped to the robot's limits and checked finite; a
zero Twist goes out on disable, SIGINT, SIGTERM and node destruction.
"""

from __future__ import annotations

import math
import re
import statistics
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Path as PathMsg
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType, JumpThreshold
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from ..errors import SourceseekError
from ..world.robots import drive_command
from . import views
from .bag import BagWriter
from .config import DIAGNOSTICS_TOPIC, MARKERS_TOPIC, PATH_TOPIC, ConfigError, SeekConfig
from .messages import make_twist, message_class, pose_of, reading_of, unwrap
from .params import ParamSpec, config_with, is_ros_own, parameter_specs

# latency: wall s from the receipt of the reading a step used to its Twist's publication;
# step_time: wall s of the step itself (the design, the clamp, the publication)
NODE_SIGNALS = (
    "t",
    "measurement_used",
    "v",
    "omega",
    "enabled",
    "safety_stop",
    "dropout_step",
    "latency",
    "step_time",
)
WARN_EVERY = 5.0  # s between repeats of the same safety warning
STEADY_READINGS = 10  # intervals that decide whether an unstamped sensor can clock the design
RATE_WINDOW = 50  # intervals the reading rate is judged over

_TYPES = {
    "bool": Parameter.Type.BOOL,
    "integer": Parameter.Type.INTEGER,
    "double": Parameter.Type.DOUBLE,
    "string": Parameter.Type.STRING,
    "double_array": Parameter.Type.DOUBLE_ARRAY,
}


def _descriptor(spec: ParamSpec) -> ParameterDescriptor:
    d = ParameterDescriptor(
        name=spec.name,
        description=spec.description,
        additional_constraints=spec.constraints,
        read_only=spec.read_only,
        dynamic_typing=spec.kind == "any",
    )
    if spec.low is not None and spec.high is not None:
        if spec.kind == "integer":
            d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high))]
        elif spec.kind == "double" and math.isfinite(spec.value):
            d.floating_point_range = [
                FloatingPointRange(from_value=spec.low, to_value=spec.high, step=0.0)
            ]
    return d


class SeekNode(Node):
    """The source-seeking controller as a ROS 2 node (see the module docstring).

    Parameters
    ----------
    config
        The validated parameter file (:func:`sourceseek.ros.config.load_seek_config`); the
        node's ROS 2 parameter overrides (``--ros-args --params-file``, ``-p``) apply over it.
    bag
        A new folder to log ``/cmd_vel``, the measurement, the pose and the state topic to
        (rosbag2, MCAP), or None. Stamps are the node's clock; when it jumps back (a
        restarted simulator) the next run goes to a new bag, ``<bag>-2``, ``<bag>-3``, ...
    cli_args
        ROS 2 command-line arguments for this node alone (``["--ros-args", "-p", ...]``).
    """

    # a run's state, set by _new_run
    _t_start: float | None
    _pending: float | None
    _last_tick: float | None
    _reading: float
    _fresh_reading: bool
    _fresh_pose: bool
    _last_valid: float | None
    _last_pose: float | None
    _heading: float | None
    _first_wait: bool
    _last_stamp: dict[str, int]
    _last_step_t: float | None
    _held: tuple[float, float, float] | None
    _pose_follows: bool
    _stamp_offset: float | None
    _last_rt: float | None
    _arrivals: list[float]
    _rate_warned: bool
    _last_raw: float | None
    _last_dropout: bool

    def __init__(
        self,
        config: SeekConfig,
        *,
        bag: str | Path | None = None,
        context: Any = None,
        cli_args: list[str] | None = None,
    ) -> None:
        super().__init__(config.node_name, context=context, cli_args=cli_args)
        try:
            config = self._with_overrides(config)
            self._bag_base = Path(bag) if bag is not None else None
            self._bag = BagWriter(bag) if bag is not None else None
        except SourceseekError:
            super().destroy_node()
            raise
        self._runs = 1
        self.config = config
        self.controller = config.make_controller()
        self.dt = self.controller.sample_time
        self.limits = config.robot.limits()
        self.objective = config.objective_field()
        self.offset = config.robot.sensor_offset
        self.fence = config.fence.build() if config.fence is not None else None
        self._warm_up(config)
        self.fence_replaced = 0  # commands the fence replaced, over the node's life
        self._position: tuple[float, float] | None = None
        self.signal_names = NODE_SIGNALS + tuple(self.controller.signal_names)
        self.warnings: deque[str] = deque(maxlen=100)  # the latest, for tests and tools
        self.late_ticks = 0
        self.enabled = config.start_enabled
        self._reading_wall = math.nan  # perf_counter at the latest reading's receipt
        self._safety: str | None = None
        self._safety_kind: str | None = None
        self._last_warn = -math.inf
        # counters over the node's life (diagnostics)
        self.dropout_steps = 0
        self.late_readings = 0  # readings whose sample was already stepped as a dropout
        self.skipped_readings = 0  # a faster sensor's readings between samples
        self._raw_intervals: deque[float] = deque(maxlen=RATE_WINDOW)
        self._period = self.controller.sample_time  # the sensor's, until measured
        self._n_raw = 0  # intervals measured
        self._fast_noted = False
        self.jitter_events = 0
        self.clamped = 0
        self._warned: dict[str, float] = {}  # node time of the last warning of each kind
        self._intervals: deque[float] = deque(maxlen=RATE_WINDOW)
        self.latencies: deque[float] = deque(maxlen=1000)
        self.readings = 0  # valid readings received
        self.trail = views.Trail()
        self._frame = "odom"  # the pose topic's frame, from its messages
        self._diag_last: tuple[float, int, int] | None = None  # wall, readings, rearms
        self._new_run()
        self._cmd_type = message_class(config.command.type)
        m = config.measurement
        stamped = self.objective is not None or hasattr(message_class(m.type)(), "header")
        # auto: a stamped sensor clocks the design from the start; an unstamped one once its
        # first intervals show a steady rate near the sample time (the timer until then)
        self.tick = config.tick if config.tick != "auto" else ("reading" if stamped else "timer")
        self._deciding = config.tick == "auto" and not stamped

        # the timer first: under sim time it is then aligned with the clock's first ticks
        self._timer = self._make_timer()
        # the watchdog runs on the wall clock: under sim time a simulator that dies freezes the
        # node's clock, so no tick and no data timeout would ever stop the robot
        self._tick_wall: float | None = None  # armed by the first tick
        self._watchdog_tripped = False
        self._watchdog_run: float | None = None
        self._wd_period = min(0.1, config.watchdog_timeout / 2)
        self._watchdog = self.create_timer(
            self._wd_period,
            self._on_watchdog,
            clock=RosClock(clock_type=ClockType.STEADY_TIME),
        )
        # a clock that jumps back (a restarted simulator, a bag played again) starts a new run
        self._jump_handler = self.get_clock().create_jump_callback(
            JumpThreshold(
                min_forward=None, min_backward=Duration(nanoseconds=-1), on_clock_change=False
            ),
            post_callback=self._on_clock_jump,
        )
        qos = QoSProfile(depth=config.qos_depth)
        self._cmd_pub: Any = self.create_publisher(self._cmd_type, config.command.topic, qos)
        self._state_pub = self.create_publisher(Float64MultiArray, config.state_topic, qos)
        self.state_topic = self._state_pub.topic_name
        if self.objective is None:
            self.create_subscription(
                message_class(m.type), m.topic, self._on_measurement, self._input_qos(m.reliability)
            )
        if config.pose.topic is not None:
            self.create_subscription(
                message_class(config.pose.type),
                config.pose.topic,
                self._on_pose,
                self._input_qos(config.pose.reliability),
            )
        self._markers_pub = self.create_publisher(MarkerArray, MARKERS_TOPIC, qos)
        self._path_pub = self.create_publisher(PathMsg, PATH_TOPIC, qos)
        self._diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC, qos)
        steady = RosClock(clock_type=ClockType.STEADY_TIME)  # off the reading -> Twist path,
        # and a few times a wall second however fast sim time runs
        if config.view_rate > 0:
            self.create_timer(1.0 / config.view_rate, self._publish_views, clock=steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=steady)
        self.create_service(Trigger, "~/enable", self._srv_enable)
        self.create_service(Trigger, "~/disable", self._srv_disable)
        self.create_service(Trigger, "~/reset", self._srv_reset)
        self._declare_parameters()
        source = m.topic if self.objective is None else f"objective at {config.pose.topic}"
        self.get_logger().info(
            f"{self.controller.name} at {1 / self.dt:g} Hz ({self.tick}-driven"
            f"{', until the readings show their rate' if self._deciding else ''}): {source} -> "
            f"{config.command.topic}; limits |v| <= {self.limits[2]:g} m/s, "
            f"|omega| <= {self.limits[3]:g} rad/s"
        )

    def _warm_up(self, config: SeekConfig) -> None:
        """Load (or compile) every kernel a step calls, seconds on a cold cache: now, on spare
        copies, not on the robot's first reading.
        """
        spare = config.make_controller()
        spare.step(0.0, 0.0, 0.0)
        spare.signals  # noqa: B018 - (the log kernel: the views and diagnostics read it)
        drive_command(0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0)
        if config.fence is not None:
            config.fence.build().command(0.0, 0.0, 0.0, 0.0, 0.0, self.dt)

    # -- parameters ----------
    def _with_overrides(self, config: SeekConfig) -> SeekConfig:
        """The file's settings with this node's ROS 2 overrides (``--params-file``, ``-p``)
        applied and validated; ``use_sim_time`` from the file unless an override sets it.
        """
        overrides = {n: p.value for n, p in self._parameter_overrides.items()}
        if "use_sim_time" in overrides:
            config = config.model_copy(update={"use_sim_time": bool(overrides["use_sim_time"])})
        elif config.use_sim_time:
            self.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
        try:
            return config_with(config, overrides, "parameter override")
        except ConfigError as exc:
            raise ConfigError(f"{self.get_name()}: {exc}") from None

    def _declare_parameters(self) -> None:
        for spec in parameter_specs(self.config).values():
            d = _descriptor(spec)
            if spec.kind == "double_array" and not spec.value:
                # (an empty list has no type of its own: declare the type, then the value)
                self.declare_parameter(spec.name, Parameter.Type.DOUBLE_ARRAY, d)
                self.set_parameters([Parameter(spec.name, Parameter.Type.DOUBLE_ARRAY, [])])
            elif spec.kind == "any":
                self.declare_parameter(spec.name, spec.value, d, ignore_override=True)
            else:
                typed = Parameter(spec.name, _TYPES[spec.kind], spec.value)
                self.declare_parameter(spec.name, typed.value, d, ignore_override=True)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """``ros2 param set``: validated as at start; applied from the next sample on."""
        changes = {p.name: p.value for p in params if not is_ros_own(p.name)}
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = config_with(self.config, changes)
            self._apply(new)
        except (ConfigError, ValueError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._note(
            "parameters set: " + ", ".join(f"{n} = {v!r}" for n, v in changes.items()),
            warn=False,
        )
        return SetParametersResult(successful=True)

    def _apply(self, config: SeekConfig) -> None:
        """Take a validated setting (only live fields differ: the others are read-only)."""
        params = config.make_controller().params
        self.controller.retune(params)
        self.config = config
        self.limits = config.robot.limits()
        self.offset = config.robot.sensor_offset
        self.fence = config.fence.build() if config.fence is not None else None

    def _make_timer(self) -> Any:
        """The tick (timer-driven) or the supervision of the readings (reading-driven: twice a
        sample, for the dropouts and the timeouts).
        """
        if self.tick == "timer":
            return self.create_timer(self.dt, self._on_tick)
        return self.create_timer(self.dt / 2, self._on_supervise)

    def _input_qos(self, reliability: str) -> QoSProfile:
        return QoSProfile(
            depth=self.config.qos_depth,
            reliability=(
                ReliabilityPolicy.BEST_EFFORT
                if reliability == "best_effort"
                else ReliabilityPolicy.RELIABLE
            ),
        )

    # -- time ----------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _record(self, topic: str | None, msgtype: str, msg: Any) -> None:
        if self._bag is not None and topic is not None:
            self._bag.write_raw(
                topic, msgtype, self.get_clock().now().nanoseconds, serialize_message(msg)
            )

    # -- inputs ----------
    def _duplicate(self, key: str, msg: Any) -> bool:
        """A stamped message with the stamp of the last one on its topic (a re-send after a
        suspected loss) carries nothing new; it must not pass for the next sample's data.
        """
        ns = self._stamp_ns(msg)
        if ns is None:
            return False
        if self._last_stamp.get(key) == ns:
            return True
        self._last_stamp[key] = ns
        return False

    def _stamp_ns(self, msg: Any) -> int | None:
        """A message's header stamp (ns), or None without a header or with an unset stamp."""
        header = getattr(msg, "header", None)
        if header is None:
            return None
        ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
        return ns or None  # an unset stamp is no stamp

    def _on_measurement(self, msg: Any) -> None:
        wall = time.perf_counter()
        if self._duplicate("measurement", msg):
            return
        m = self.config.measurement
        try:
            value = m.scale * reading_of(msg) + m.offset
        except (TypeError, ValueError, OverflowError):
            value = math.nan
        self._take_reading(value, wall, self._stamp_ns(msg))
        self._record(m.topic, m.type, msg)  # after the step: not on the path to the Twist

    def _on_pose(self, msg: Any) -> None:
        wall = time.perf_counter()
        if self._duplicate("pose", msg):
            return
        x, y, yaw = pose_of(msg)
        if all(math.isfinite(v) for v in (x, y, yaw)):  # a bad pose is no pose
            self._heading = unwrap(self._heading, yaw)
            self._position = (x, y)
            self.trail.add(x, y, yaw)
            header = getattr(msg, "header", None)
            if header is not None and header.frame_id:
                self._frame = header.frame_id
            self._fresh_pose = True
            self._last_pose = self._now()
            if self.objective is not None:  # the pose is the measurement
                th = self._heading
                px, py = x + self.offset * math.cos(th), y + self.offset * math.sin(th)
                self._take_reading(float(self.objective.value((px, py))), wall, self._stamp_ns(msg))
            elif self._held is not None:
                self._step_held()
            else:
                self._maybe_resolve_pending()
        self._record(self.config.pose.topic, self.config.pose.type, msg)

    def _take_reading(self, value: float, wall: float, stamp_ns: int | None = None) -> None:
        self._reading, self._reading_wall = value, wall
        if not math.isfinite(value):
            self._fresh_reading = False
            self._pending = self._held = None
            self._safe_stop(
                f"non-finite measurement ({value!r}) on "
                f"{self.config.measurement.topic}: robot stopped until valid "
                "readings return"
            )
            return
        now = self._now()
        self._last_valid = now
        self.readings += 1
        if self.tick == "reading":
            self._on_reading(value, wall, self._reading_time(stamp_ns, now))
            return
        self._fresh_reading = True
        self._maybe_resolve_pending()
        if self._deciding and self._decide_tick(now) and self._fresh_reading:
            self._fresh_reading = False  # (not yet stepped by a tick: now by its arrival)
            self._on_reading(value, wall, now)

    # -- timer-driven ----------
    def _ready(self) -> bool:
        pose_ok = self.config.pose.topic is None or self._fresh_pose
        return self._fresh_reading and pose_ok

    def _maybe_resolve_pending(self) -> None:
        if self._pending is None or not self._ready() or not self.enabled:
            return
        if self._now() - self._pending <= self.config.wait_fraction * self.dt:
            t, self._pending = self._pending, None
            self._step(t)

    # -- reading-driven ----------
    def _reading_time(self, stamp_ns: int | None, now: float) -> float:
        """The reading's time on the node's clock: its stamp, carried over by the offset between
        the two clocks (the sensor's need not be the node's), or its arrival without a stamp or
        when the stamps jump against the arrivals by more than the measurement timeout.
        """
        if stamp_ns is None:
            return now
        stamp = stamp_ns * 1e-9
        if self._stamp_offset is None or abs(stamp + self._stamp_offset - now) > (
            self.config.measurement_timeout
        ):
            if self._stamp_offset is not None and self._due("stamps"):
                self._note(
                    f"reading stamps jumped by {stamp + self._stamp_offset - now:+.3f} s against "
                    "their arrival: timed by arrival from here"
                )
            # (no earlier than the next sample: the design's clock never runs back)
            after = self._last_rt + self.dt if self._last_rt is not None else now
            self._stamp_offset = max(now, after) - stamp
        return stamp + self._stamp_offset

    def _on_reading(self, value: float, wall: float, rt: float) -> None:
        period = self._sensor_period(rt)
        last = self._last_step_t
        # the next sample is due a sample time after the last step: a reading counts for it
        # from half a sensor period before (half a sample for a sensor at the sample time)
        if last is not None and rt < last + self.dt - 0.5 * min(period, self.dt):
            if self._last_dropout:  # its sample was stepped as a dropout: it came too late
                self.late_readings += 1
            else:  # a sensor faster than the sample time: this one falls between samples
                self.skipped_readings += 1
            return
        if period < 0.75 * self.dt and not self._fast_noted:
            self._fast_noted = True
            self._note(
                f"readings come every {period:.4f} s, faster than the sample time "
                f"({self.dt:g} s): each step takes the first reading at its time",
                warn=False,
            )
        self._check_interval(rt, decimating=period < 0.75 * self.dt)
        self._held = (value, wall, rt)
        if self._pose_follows and self.config.pose.topic is not None and not self._fresh_pose:
            return  # the pose of this sample is on its way: _on_pose or _on_supervise steps
        self._step_held()

    def _step_held(self) -> None:
        """Step the held reading (with the latest pose), after any samples it missed."""
        if self._held is None:
            return
        value, wall, rt = self._held
        self._held = None
        if not self.enabled:
            return
        now = self._now()
        reason = self._unsafe(now)
        if reason is not None:
            self._safe_stop(reason)
            return
        self._resume()
        last = self._last_step_t
        if last is not None and rt - last <= self.config.measurement_timeout:
            # samples that never came: dropout steps first, so the design's clock stays right
            missing = round((rt - last) / self.dt) - 1
            for k in range(1, max(0, missing) + 1):
                self._fresh_reading = False
                self._step(last + k * self.dt)
        self._reading, self._reading_wall, self._fresh_reading = value, wall, True
        self._step(rt)

    def _sensor_period(self, rt: float) -> float:
        """The sensor's own period: the median interval of its recent readings (every one,
        stepped or not), the sample time until there are a few.
        """
        last, self._last_raw = self._last_raw, rt
        if last is not None and 0.0 < rt - last <= 1.5 * self.dt:
            self._raw_intervals.append(rt - last)
            self._n_raw += 1
            # (the median at the third interval, then every tenth: it is on the path from
            # reading to Twist, and a sensor's period does not change by the reading)
            if self._n_raw == 3 or self._n_raw % 10 == 0:
                self._period = statistics.median(self._raw_intervals)
        return self._period

    def _check_interval(self, rt: float, decimating: bool = False) -> None:
        last, self._last_rt = self._last_rt, rt
        if last is None:
            return
        gap = rt - last
        if gap > 1.5 * self.dt:
            return  # missing readings, not jitter
        self._intervals.append(gap)
        # (a faster sensor's steps lie a sample apart to within its period: not jitter)
        if not decimating and abs(gap - self.dt) > self.config.jitter_tolerance * self.dt:
            self.jitter_events += 1
            if self._due("jitter"):
                self._note(
                    f"readings {gap * 1e3:.1f} ms apart against a sample time of "
                    f"{self.dt * 1e3:g} ms (jitter beyond {self.config.jitter_tolerance:.0%}; "
                    f"{self.jitter_events} so far)"
                )
        if len(self._intervals) == RATE_WINDOW and not self._rate_warned:
            period = statistics.median(self._intervals)
            if abs(period - self.dt) > 0.1 * self.dt:
                self._rate_warned = True
                self._note(
                    f"readings come every {period:.4f} s but design.sample_time is {self.dt:g} "
                    "s: the design's filters assume its sample time; set design.sample_time "
                    "to the sensor's period"
                )

    def _decide_tick(self, now: float) -> bool:
        """``tick: auto`` with an unstamped sensor: once its first intervals are known, let it
        clock the design if they are steady and near the sample time, else keep the timer.
        True when the readings take over.
        """
        self._arrivals.append(now)
        if len(self._arrivals) <= STEADY_READINGS:
            return False
        self._deciding = False
        gaps = np.diff(self._arrivals)
        tol = self.config.jitter_tolerance * self.dt
        if abs(float(np.median(gaps)) - self.dt) <= tol and np.all(
            np.abs(gaps - self.dt) <= 2 * tol
        ):
            self.tick = "reading"
            self._timer.cancel()
            self._timer = self._make_timer()
            self._pending = None
            self._last_rt = self._last_step_t
            self._note(
                "readings arrive steadily at the sample time: each now steps the design", warn=False
            )
            return True
        self._note(
            f"readings arrive every {float(np.median(gaps)):.3f} s (sample time {self.dt:g} "
            "s), not steadily at the sample time: the design keeps its timer",
            warn=False,
        )
        return False

    def _on_supervise(self) -> None:
        """Reading-driven, twice a sample: step a held reading whose pose did not come, step a
        dropout for a reading that did not, stop the robot when the data stops.
        """
        self._tick_wall = time.monotonic()
        if self._watchdog_tripped:
            self._watchdog_tripped = False
            self._note("the clock moves again", warn=False)
        if not self.enabled:
            return
        now = self._now()
        wait = self.config.wait_fraction * self.dt
        if self._held is not None and now - self._held[2] > wait:
            if self._pose_follows and self.config.pose.topic is not None:
                self._pose_follows = False
                self._note(
                    "no pose came with a reading: poses are not in step with the readings, so "
                    "each step takes the latest pose",
                    warn=False,
                )
            self._step_held()
            return
        reason = self._unsafe(now)
        if reason is not None:
            if self._t_start is not None or self._last_valid is not None or not self._first_wait:
                self._safe_stop(reason)
            self._first_wait = False
            return
        last = self._last_step_t
        if last is not None and self._held is None and now > last + self.dt + wait:
            self._fresh_reading = False  # the reading is late: a dropout, the design predicts
            self._step(last + self.dt)

    def _resume(self) -> None:
        if self._safety is not None:
            self._note(f"valid data again: {self.controller.name} resumes", warn=False)
            self._safety = self._safety_kind = None

    # -- the control step ----------
    def _on_watchdog(self) -> None:
        """No tick (the node's clock stood still) for ``watchdog_timeout`` s of wall time: a
        zero Twist, once, with a warning; the ticks lift it when the clock moves again.
        """
        wall = time.monotonic()
        late = self._watchdog_run is not None and wall - self._watchdog_run > 3 * self._wd_period
        self._watchdog_run = wall
        if self._tick_wall is None:
            return
        if late:
            # the watchdog itself ran late: this process was starved (an overloaded computer),
            # so the ticks were held up too; watch afresh rather than blame the clock
            self._tick_wall = max(self._tick_wall, wall)
            return
        idle = wall - self._tick_wall
        if self.enabled and idle > self.config.watchdog_timeout and not self._watchdog_tripped:
            self._watchdog_tripped = True
            self.publish_zero()
            self._note(
                f"no clock progress for {idle:.2f} s of wall time (the simulator or the clock "
                "source is gone?): robot stopped until the clock moves again"
            )

    def _on_tick(self) -> None:
        self._tick_wall = time.monotonic()
        if self._watchdog_tripped:
            self._watchdog_tripped = False
            self._note("the clock moves again", warn=False)
        now = self._now()
        if self._last_tick is not None and now - self._last_tick > 1.5 * self.dt:
            # the executor fell behind (an overloaded computer): samples were skipped
            self.late_ticks += 1
            if self._due("late ticks"):
                self._note(
                    f"tick {now - self._last_tick:.3f} s after the last one (sample "
                    f"time {self.dt:g} s): the node is falling behind; "
                    f"{self.late_ticks} late ticks so far"
                )
        self._last_tick = now
        if self._pending is not None:
            # Last tick's reading did not come within the wait: that step is a dropout, and a
            # reading that came after the wait belongs to this tick, not that one.
            t, self._pending = self._pending, None
            fresh, self._fresh_reading = self._fresh_reading, False
            self._step(t)
            self._fresh_reading = fresh
        if not self.enabled:
            return
        reason = self._unsafe(now)
        if reason is not None and self._t_start is None and self._first_wait:
            # A run's first tick waits for its data like any tick (in lock-step the first
            # reading and pose may arrive just after the clock); a stop comes at the next.
            self._first_wait = False
            self._pending = now
            return
        if reason is not None:
            self._safe_stop(reason)
            return
        self._resume()
        if self._ready() or self.config.wait_fraction == 0.0:
            self._step(now)
        else:
            self._pending = now

    def _on_clock_jump(self, jump: Any) -> None:
        if jump.delta.nanoseconds >= 0:
            return
        self._note(
            f"clock jumped back by {-jump.delta.nanoseconds * 1e-9:.3f} s (a "
            "restarted simulator or bag): the design starts afresh"
        )
        self._new_run()
        self._runs += 1
        if self._bag is not None and self._bag_base is not None:  # a new bag per run: a bag's
            # stamps must not go back
            self._bag.close()
            path = self._bag_base.with_name(f"{self._bag_base.name}-{self._runs}")
            try:
                self._bag = BagWriter(path)
                self._note(f"logging run {self._runs} to {path}", warn=False)
            except SourceseekError as exc:
                self._bag = None
                self._note(f"not logging run {self._runs}: {exc}")

    def _new_run(self) -> None:
        """No run yet (or forget the last one): the next reading (and pose) start the design
        afresh.
        """
        self._t_start = None  # node time of the run's first step
        self._pending = None  # a tick waiting for its reading
        self._last_tick = None
        self._reading = math.nan  # latest reading (scaled), NaN if non-finite
        self._fresh_reading = self._fresh_pose = False
        self._last_valid = None  # node time of the last finite reading
        self._last_pose = None
        self._heading = None
        self._position = None
        self._first_wait = True
        self._last_stamp = {}
        self._last_step_t = None  # node time of the last step (reading-driven: of its reading)
        self._held = None  # reading-driven: (value, wall, time) of a reading awaiting its pose
        self._pose_follows = True  # poses have come with every reading so far
        self._stamp_offset = None  # node clock - the readings' stamps
        self._last_rt = None
        self._last_raw = None  # the time of the last reading, stepped or not
        self._last_dropout = False  # the last step was a dropout
        self._arrivals = []  # tick auto, unstamped: the first readings' arrivals
        self._rate_warned = False
        if hasattr(self, "trail"):
            self.trail.clear()  # a new run draws a new path

    def _unsafe(self, now: float) -> str | None:
        timeout = self.config.measurement_timeout
        if not math.isfinite(self._reading) and self._last_valid is not None:
            return "the last measurement was not finite: robot stopped"
        if self._last_valid is None:
            return "waiting for the first measurement: robot stopped"
        if now - self._last_valid > timeout:
            return (
                f"no valid measurement for {now - self._last_valid:.2f} s (timeout "
                f"{timeout:g} s): robot stopped until readings return"
            )
        if self.config.pose.topic is not None and (
            self._last_pose is None or now - self._last_pose > timeout
        ):
            return f"no pose on {self.config.pose.topic} within {timeout:g} s: robot stopped"
        return None

    def _step(self, t: float) -> None:
        """One controller sample at node time ``t``, with this sample's reading if it came."""
        value = self._reading if self._fresh_reading else None
        latency_from = self._reading_wall if self._fresh_reading else math.nan
        if self._t_start is None:
            if value is None:
                return  # a run starts on its first reading
            self._t_start = t
            self.controller.reset(0.0, self._heading if self._heading is not None else 0.0)
        self._fresh_reading = self._fresh_pose = False
        self._last_step_t = t
        self._last_dropout = value is None
        begin = time.perf_counter()
        cmd = self.controller.step(t - self._t_start, value, self._heading)
        v, w = self._fenced(cmd.v, cmd.omega)
        v, w = self.clamp(v, w)
        self._publish(v, w)
        end = time.perf_counter()
        if value is None:
            self.dropout_steps += 1
        else:
            self.latencies.append(end - latency_from)
        self._publish_state(
            t - self._t_start,
            value,
            v,
            w,
            dropout=value is None,
            latency=end - latency_from,
            step_time=end - begin,
        )

    def _fenced(self, v: float, omega: float) -> tuple[float, float]:
        """The command the workspace fence lets through (all of it without a fence)."""
        if self.fence is None or self._position is None or self._heading is None:
            return v, omega
        if not (math.isfinite(v) and math.isfinite(omega)):
            return v, omega  # the clamp replaces it by a zero
        x, y = self._position
        v2, w2, hit = self.fence.command(x, y, self._heading, v, omega, self.dt)
        if hit:
            self.fence_replaced += 1
            if self._due("fence"):  # not once per sample
                self._note(
                    f"fence: a command that would leave the workspace was "
                    f"{'stopped' if self.fence.action == 'stop' else 'turned back inside'} "
                    f"({self.fence_replaced} so far)"
                )
        return v2, w2

    def clamp(self, v: float, omega: float) -> tuple[float, float]:
        """The command within the robot's limits (speed, turn rate, wheel speed keeping the
        turning radius: ``robots.drive_command`` without the driver's truncation); a non-finite
        command is a zero.
        """
        if not (math.isfinite(v) and math.isfinite(omega)):
            self._note(f"non-finite command ({v!r}, {omega!r}) replaced by zero")
            return 0.0, 0.0
        r, sep, vmax, wmax = self.limits
        if sep > 0.0:
            out = drive_command(v, omega, r, sep, vmax, wmax, 0.0)[:2]
        else:
            out = max(-vmax, min(vmax, v)), max(-wmax, min(wmax, omega))
        if out != (v, omega):
            self.clamped += 1
        return out

    # -- outputs ----------
    def _publish(self, v: float, omega: float) -> None:
        msg = make_twist(
            self._cmd_type, v, omega, self.get_clock().now().to_msg(), self.config.command.frame_id
        )
        self._cmd_pub.publish(msg)
        self._record(self.config.command.topic, self.config.command.type, msg)

    def publish_zero(self) -> None:
        """Stop the robot now."""
        self._publish(0.0, 0.0)

    def _publish_state(
        self,
        t: float,
        value: float | None,
        v: float,
        w: float,
        *,
        dropout: bool,
        latency: float,
        step_time: float = math.nan,
    ) -> None:
        node = (
            t,
            math.nan if value is None else value,
            v,
            w,
            float(self.enabled),
            float(self._safety is not None),
            float(dropout),
            latency,
            step_time,
        )
        sig = self.controller.signals
        data = np.array(node + tuple(sig[n] for n in self.controller.signal_names))
        msg = Float64MultiArray()
        msg.layout.dim = [
            MultiArrayDimension(label=",".join(self.signal_names), size=data.size, stride=data.size)
        ]
        msg.data = data.tolist()
        self._state_pub.publish(msg)
        self._record(self.state_topic, "std_msgs/msg/Float64MultiArray", msg)

    # -- live views ----------
    def status(self, sig: dict[str, float] | None = None) -> tuple[str, str]:
        """``(level, message)``: ok/warn/error and what the node is doing, and why (``sig``:
        the design's signals, if already read).
        """
        if self._safety is not None:
            return "warn", f"safety stop: {self._safety}"
        if self._watchdog_tripped:
            return "error", "safety stop: the clock stands still"
        if not self.enabled:
            return "ok", "disabled (~/enable to seek)"
        if self._t_start is None:
            return "ok", "waiting for the first reading"
        sig = self.controller.signals if sig is None else sig
        rearms = int(sig.get("rearms", 0))
        if self._diag_last is not None and rearms > self._diag_last[2]:
            return "ok", f"re-armed: seeking again ({rearms} re-arms so far)"
        if sig.get("stopped", 0.0) > 0.5:
            return "ok", "stopped at the source (the evidence says so)"
        return "ok", "seeking"

    def diagnostic_values(self, sig: dict[str, float] | None = None) -> dict[str, Any]:
        """The numbers ``/diagnostics`` reports."""
        wall = time.monotonic()
        rearms = int((self.controller.signals if sig is None else sig).get("rearms", 0))
        rate = math.nan
        if self._diag_last is not None and wall > self._diag_last[0]:
            rate = (self.readings - self._diag_last[1]) / (wall - self._diag_last[0])
        lat = np.array(self.latencies) if self.latencies else np.array([math.nan])
        return {
            "design": self.controller.name,
            "tick": self.tick,
            "sample_time_s": self.dt,
            "reading_rate_hz": rate,
            "latency_p50_ms": float(np.median(lat)) * 1e3,
            "latency_p99_ms": float(np.percentile(lat, 99)) * 1e3,
            "readings": self.readings,
            "dropout_steps": self.dropout_steps,
            "late_readings": self.late_readings,
            "skipped_readings": self.skipped_readings,
            "jitter_events": self.jitter_events,
            "late_ticks": self.late_ticks,
            "clamped_commands": self.clamped,
            "fence_replaced": self.fence_replaced,
            "rearms": rearms,
            "safety_stop": self._safety or "",
        }

    def _publish_diagnostics(self) -> None:
        sig = self.controller.signals  # (read once for both)
        level, message = self.status(sig)
        values = self.diagnostic_values(sig)
        self._diag_last = (time.monotonic(), self.readings, int(values["rearms"]))
        msg = views.diagnostics(
            f"{self.get_name()}: source seeking",
            level,
            message,
            values,
            self.get_clock().now().to_msg(),
        )
        self._diag_pub.publish(msg)
        self._record(DIAGNOSTICS_TOPIC, "diagnostic_msgs/msg/DiagnosticArray", msg)

    def _publish_views(self) -> None:
        stamp = self.get_clock().now().to_msg()
        sig = self.controller.signals
        gradient = (sig["grad_x"], sig["grad_y"]) if "grad_x" in sig else None
        fence = self.fence.polygon.tolist() if self.fence is not None else None
        markers = views.markers(
            frame=self._frame,
            stamp=stamp,
            trail=self.trail,
            position=self._position,
            gradient=gradient,
            amplitude=sig.get("a"),
            fence=fence,
            state=self.status(sig)[1].split(":")[0],
        )
        self._markers_pub.publish(markers)
        self._record(self._markers_pub.topic_name, "visualization_msgs/msg/MarkerArray", markers)
        if self.trail.points:
            path = views.path_message(self.trail, self._frame, stamp)
            self._path_pub.publish(path)
            self._record(self._path_pub.topic_name, "nav_msgs/msg/Path", path)

    def _due(self, kind: str) -> bool:
        """Whether a warning of ``kind`` is due (none in the last ``WARN_EVERY`` s); if so, it
        counts as given now. Repeated conditions warn once, then as reminders, not per sample.
        """
        now = self._now()
        if now - self._warned.get(kind, -math.inf) < WARN_EVERY:
            return False
        self._warned[kind] = now
        return True

    def _note(self, text: str, warn: bool = True) -> None:
        if warn:  # (rclpy wants one severity per call site)
            self.warnings.append(text)
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    def _safe_stop(self, reason: str) -> None:
        self.publish_zero()
        now = self._now()
        # once per kind of stop (its numbers aside: "no valid measurement for 0.51 s" and
        # "... 0.62 s" are one state), then a reminder every WARN_EVERY s
        kind = re.sub(r"[0-9.]+", "#", reason)
        if kind != self._safety_kind or now - self._last_warn >= WARN_EVERY:
            self._note(reason)
            self._last_warn = now
        self._safety = reason
        self._safety_kind = kind
        t = math.nan if self._t_start is None else now - self._t_start
        self._publish_state(t, None, 0.0, 0.0, dropout=True, latency=math.nan)

    # -- services ----------
    def _srv_enable(self, request: Any, response: Any) -> Any:
        self.enabled = True
        response.success, response.message = True, "enabled"
        return response

    def _srv_disable(self, request: Any, response: Any) -> Any:
        self.enabled = False
        self._pending = self._held = None
        self.publish_zero()
        response.success, response.message = True, "disabled: robot stopped"
        return response

    def _srv_reset(self, request: Any, response: Any) -> Any:
        self._new_run()  # the next reading starts the design afresh, as a new run
        response.success, response.message = True, f"{self.controller.name} reset"
        return response

    def on_stop(self) -> None:
        """The process is ending (SIGINT, SIGTERM): no more steps, and stop the robot."""
        self._timer.cancel()
        self._watchdog.cancel()
        self.enabled = False
        self._pending = self._held = None
        self.publish_zero()
        self.get_logger().info("stopping: zero Twist published")

    def destroy_node(self) -> None:
        """Stop the robot, close the bag, then destroy."""
        try:
            self.publish_zero()
        except Exception:  # noqa: BLE001 - the context may already be gone
            pass
        if self._bag is not None:
            self._bag.close()
        super().destroy_node()
