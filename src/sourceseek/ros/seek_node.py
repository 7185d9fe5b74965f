"""The controller node: the same :class:`~sourceseek.designs.base.Controller` the simulator
runs, reading a sensor topic and publishing ``/cmd_vel``; every setting is a ROS 2 parameter
(:mod:`sourceseek.ros.params`), and the gains and limits may be set during a run.

When the design steps (a step per reading at its time, or per tick of a timer; dropouts; late
and skipped readings) is the timing policy's, :mod:`sourceseek.ros.timing`, which needs no
ROS 2; the watchdog, the fence and the clamp are :mod:`sourceseek.ros.safety`'s, the status and
diagnostics :mod:`sourceseek.ros.telemetry`'s. This node wires them to topics, timers,
parameters and services.

Safety: no valid reading (or, with a pose topic, no pose) for ``measurement_timeout`` seconds, or
a non-finite reading, stops the robot (zero Twist every tick, a warning), and the controller is
frozen until data returns; every command is clamped to the robot's limits and checked finite; a
zero Twist goes out on disable, SIGINT, SIGTERM and node destruction.
"""

from __future__ import annotations

import math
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
from sensor_msgs.msg import LaserScan
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from ..errors import SourceseekError
from ..safety.barrier import BLIND, FREE, G_KEEP, STATUS, STOPPED, SafetyFilter
from ..world.robots import drive_command
from . import safety, telemetry, views
from .bag import BagWriter
from .config import DIAGNOSTICS_TOPIC, MARKERS_TOPIC, PATH_TOPIC, ConfigError, SeekConfig
from .messages import make_twist, message_class, pose_of, reading_of, unwrap
from .params import ParamSpec, config_with, is_ros_own, parameter_specs
from .timing import StepTiming

# s: a scan is placed at the pose whose stamp is nearest its own, if one is this near
POSE_SLACK = 0.1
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
        # the safety layer: the lidar's scans, placed with the odometry, filter every command
        self.guard = self._guard(config)
        self.layer_counts = dict.fromkeys(STATUS[1:], 0)  # steps it changed, stopped, blinded
        self._pending_scan: Any = None
        self._poses: deque[tuple[float, float, float, float]] = deque(maxlen=200)  # t, x, y, yaw
        self._warm_up(config)
        self.fence_replaced = 0  # commands the fence replaced, over the node's life
        self._position: tuple[float, float] | None = None
        self._heading: float | None = None
        self._last_stamp: dict[str, int] = {}  # the last stamp on each input topic
        self._reading_stamp: float | None = None  # the latest reading's stamp, s (None: none)
        self.reading_age = math.nan  # its age when it was stepped, s (NaN: not known)
        self.signal_names = telemetry.NODE_SIGNALS + tuple(self.controller.signal_names)
        self.warnings: deque[str] = deque(maxlen=100)  # the latest, for tests and tools
        self.safety_stop = safety.SafetyStop()
        # counters over the node's life (diagnostics)
        self.dropout_steps = 0
        self.clamped = 0
        self._warned: dict[str, float] = {}  # node time of the last warning of each kind
        self.latencies: deque[float] = deque(maxlen=1000)
        self.trail = views.Trail()
        self._frame = "odom"  # the pose topic's frame, from its messages
        self._diag_last: tuple[float, int, int] | None = None  # wall, readings, rearms
        self._cmd_type = message_class(config.command.type)
        m = config.measurement
        stamped = self.objective is not None or hasattr(message_class(m.type)(), "header")
        # auto: a stamped sensor clocks the design from the start; an unstamped one once its
        # first intervals show a steady rate near the sample time (the timer until then)
        self.timing = StepTiming(config, self.dt, self, stamped)

        # the timer first: under sim time it is then aligned with the clock's first ticks
        self._timer = self._make_timer()
        # the watchdog runs on the wall clock: under sim time a simulator that dies freezes the
        # node's clock, so no tick and no data timeout would ever stop the robot
        self.watchdog = safety.Watchdog(
            config.watchdog_timeout, min(0.1, config.watchdog_timeout / 2)
        )
        self._watchdog = self.create_timer(
            self.watchdog.period,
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
        if self.guard is not None:  # first: a scan that comes with a reading is served before it
            self.create_subscription(
                LaserScan, config.safety.scan_topic, self._on_scan, self._input_qos("best_effort")
            )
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
            f"{self.controller.name} at {1 / self.dt:g} Hz ({self.timing.tick}-driven"
            f"{', until the readings show their rate' if self.timing.deciding else ''}): "
            f"{source} -> {config.command.topic}; {self.limits_text()}"
        )

    def limits_text(self) -> str:
        """The limits every command is clamped to, where they come from, and those the design
        drives within itself (a design that takes the robot's limits, as robust does).
        """
        r, sep, vmax, wmax = self.limits
        preset = self.config.robot.preset
        text = (
            f"robot {preset or '(no preset)'}: |v| <= {vmax:g} m/s, |omega| <= {wmax:g} rad/s"
            + (f", wheels {sep:g} m apart of radius {r:g} m" if sep > 0 else "")
        )
        params = self.controller.params
        own = [n for n in ("max_speed", "max_turn_rate") if getattr(params, n, None) is not None]
        if own:
            text += f"; {self.controller.name} drives within " + ", ".join(
                f"{n} {getattr(params, n):g}" for n in own
            )
        return text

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
        if self.guard is not None:
            spare_guard = self._guard(config)
            assert spare_guard is not None
            spare_guard.take_scan(
                stamp=0.0,
                pose=(0.0, 0.0, 0.0),
                mount=(0.0, 0.0),
                angle_min=0.0,
                increment=0.02,
                ranges=[1.0] * 314,
                range_min=0.1,
                range_max=3.5,
            )
            spare_guard.command(0.0, (0.0, 0.0, 0.0), 0.1, 0.0)
            spare.guarded(1, 0.1, 0.0, (0.0, 0.0))

    def _guard(self, config: SeekConfig) -> SafetyFilter | None:
        """The safety layer for ``config`` (None: off)."""
        if not config.safety_on:
            return None
        return SafetyFilter(config.safety.kernel_config(config.robot, self.dt))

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
        if hasattr(self, "add_pre_set_parameters_callback"):  # Iron and newer
            self.add_pre_set_parameters_callback(self._with_other_shape_cleared)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    @staticmethod
    def _with_other_shape_cleared(params: list[Parameter]) -> list[Parameter]:
        """A fence set to a box clears the polygon and the other way round, in the parameters
        too (so ``ros2 param get`` reads back the fence in effect).
        """
        names = {p.name for p in params}
        extra: list[Parameter] = []
        for shape, other in (("fence.box", "fence.polygon"), ("fence.polygon", "fence.box")):
            given = [p for p in params if p.name == shape]
            if given and len(given[0].value or []) and other not in names:
                extra.append(Parameter(other, Parameter.Type.DOUBLE_ARRAY, []))
        return params + extra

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
        self.note(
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
        if self.guard is not None:  # new settings, the scan kept
            self.guard.config = np.ascontiguousarray(
                config.safety.kernel_config(config.robot, self.dt)
            )
        self.timing.config = config
        self.watchdog.timeout = config.watchdog_timeout

    @property
    def enabled(self) -> bool:
        """The node seeks (``~/enable``, ``~/disable``; ``start_enabled`` at start)."""
        return self.timing.enabled

    def _make_timer(self) -> Any:
        """The tick (timer-driven) or the supervision of the readings (reading-driven: twice a
        sample, for the dropouts and the timeouts).
        """
        if self.timing.tick == "timer":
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
        stamp_ns = self._stamp_ns(msg)
        self._reading_stamp = None if stamp_ns is None else stamp_ns * 1e-9
        self.timing.on_reading(value, wall, stamp_ns, self._now())
        self._record(m.topic, m.type, msg)  # after the step: not on the path to the Twist

    def _on_pose(self, msg: Any) -> None:
        wall = time.perf_counter()
        if self._duplicate("pose", msg):
            return
        x, y, yaw = pose_of(msg)
        if all(math.isfinite(v) for v in (x, y, yaw)):  # a bad pose is no pose
            self._heading = unwrap(self._heading, yaw)
            self._position = (x, y)
            stamp_ns = self._stamp_ns(msg)
            stamp = self._now() if stamp_ns is None else stamp_ns * 1e-9
            self._poses.append((stamp, x, y, self._heading))
            self.trail.add(x, y, yaw)
            header = getattr(msg, "header", None)
            if header is not None and header.frame_id:
                self._frame = header.frame_id
            now = self._now()
            self.timing.on_pose(now, is_reading=self.objective is not None)
            if self.objective is not None:  # the pose is the measurement
                th = self._heading
                px, py = x + self.offset * math.cos(th), y + self.offset * math.sin(th)
                value = float(self.objective.value((px, py)))
                self._reading_stamp = None if stamp_ns is None else stamp
                self.timing.on_reading(value, wall, stamp_ns, now)
        self._record(self.config.pose.topic, self.config.pose.type, msg)

    def _on_scan(self, msg: Any) -> None:
        """A lidar scan for the safety layer, kept until the next step places it at the pose of
        its own stamp (odometry and scans arrive in either order).
        """
        if self._duplicate("scan", msg):
            return
        if self.guard is not None:
            frame, want = msg.header.frame_id, self.config.safety.scan_frame
            if frame != want:
                self._scan_refused(
                    f"its frame is {frame!r}, not {want!r} (set safety.scan_frame to the "
                    "lidar's frame)"
                )
            else:
                self._pending_scan = msg
        self._record(self.config.safety.scan_topic, "sensor_msgs/msg/LaserScan", msg)

    def _scan_refused(self, problem: str) -> None:
        if self.due("scan"):
            self.note(
                f"safety: a scan on {self.config.safety.scan_topic} refused: {problem}; the "
                f"last good one holds until it is {self.config.safety.scan_timeout:g} s old"
            )

    def _place_scan(self) -> None:
        """Give the layer the scan that came since the last step, placed at the pose nearest its
        stamp; one the layer cannot trust is refused, said, and the last one ages on.
        """
        msg, self._pending_scan = self._pending_scan, None
        if msg is None or self.guard is None:
            return
        stamp_ns = self._stamp_ns(msg)
        stamp = self._now() if stamp_ns is None else stamp_ns * 1e-9
        near = min(self._poses, key=lambda p: abs(p[0] - stamp), default=None)
        if near is None or abs(near[0] - stamp) > POSE_SLACK:
            self._scan_refused(f"no pose within {POSE_SLACK:g} s of its stamp to place it with")
            return
        problem = self.guard.take_scan(
            stamp=stamp,
            pose=near[1:],
            mount=self.config.safety.geometry(self.config.robot)[1],
            angle_min=float(msg.angle_min),
            increment=float(msg.angle_increment),
            ranges=np.asarray(msg.ranges, dtype=float),
            range_min=float(msg.range_min),
            range_max=float(msg.range_max),
        )
        if problem is not None:
            self._scan_refused(problem)

    # -- the timing policy's requests (TimingSink) ----------
    def resume(self) -> None:
        if self.safety_stop.clear():
            self.note(f"valid data again: {self.controller.name} resumes", warn=False)

    def retimed(self) -> None:
        self._timer.cancel()
        self._timer = self._make_timer()

    def _on_supervise(self) -> None:
        self._ticked()
        self.timing.on_supervise(self._now())

    def _ticked(self) -> None:
        if self.watchdog.ticked(time.monotonic()):
            self.note("the clock moves again", warn=False)

    # -- the control step ----------
    def _on_watchdog(self) -> None:
        """No tick (the node's clock stood still) for ``watchdog_timeout`` s of wall time: a
        zero Twist, once, with a warning; the ticks lift it when the clock moves again.
        """
        idle = self.watchdog.check(time.monotonic(), self.enabled)
        if idle is not None:
            self.publish_zero()
            self.note(
                f"no clock progress for {idle:.2f} s of wall time (the simulator or the clock "
                "source is gone?): robot stopped until the clock moves again"
            )

    def _on_tick(self) -> None:
        self._ticked()
        self.timing.on_tick(self._now())

    def _on_clock_jump(self, jump: Any) -> None:
        if jump.delta.nanoseconds >= 0:
            return
        self.note(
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
                self.note(f"logging run {self._runs} to {path}", warn=False)
            except SourceseekError as exc:
                self._bag = None
                self.note(f"not logging run {self._runs}: {exc}")

    def _new_run(self) -> None:
        """Forget the run: the next reading (and pose) start the design afresh."""
        self.timing.new_run()
        self._heading = None
        self._position = None
        self._last_stamp = {}
        self.trail.clear()  # a new run draws a new path

    def step(self, t: float, value: float | None, wall: float, first: bool) -> None:
        """One controller sample at node time ``t`` (the timing policy's choice), with this
        sample's reading (None: a dropout) received at ``wall``.
        """
        t_start = self.timing.t_start
        assert t_start is not None  # (the policy starts a run before it steps one)
        if first:
            self.controller.reset(0.0, self._heading if self._heading is not None else 0.0)
        begin = time.perf_counter()
        age = self._reading_age() if value is not None else 0.0
        cmd = self.controller.step(t - t_start, value, self._heading, age)
        v, w = self._fenced(cmd.v, cmd.omega)
        status = FREE
        if self.guard is not None:
            self._place_scan()
            v, w, status = self._guarded(t, v, w)
        v, w = self.clamp(v, w)
        self._publish(v, w)
        if self.guard is not None:  # the design's next sample dead-reckons from what the
            # wheels get: the command as the TurtleBot3's driver truncates it
            gap, bearing = self.guard.nearest
            r, sep, vmax, wmax = self.limits
            quant = 0.01 if self.config.robot.preset else 0.0
            wheels = drive_command(v, w, r, sep, vmax, wmax, quant)[:2] if status else None
            self.controller.guarded(status, gap, bearing, wheels)
        end = time.perf_counter()
        if value is None:
            self.dropout_steps += 1
        else:
            self.latencies.append(end - wall)
        self._publish_state(
            t - t_start,
            value,
            v,
            w,
            dropout=value is None,
            latency=end - wall,
            step_time=end - begin,
        )

    def _fenced(self, v: float, omega: float) -> tuple[float, float]:
        """The command the workspace fence lets through (all of it without a fence)."""
        v2, w2, hit = safety.fenced(self.fence, self._position, self._heading, v, omega, self.dt)
        if hit and self.fence is not None:
            self.fence_replaced += 1
            if self.due("fence"):  # not once per sample
                self.note(
                    f"fence: a command that would leave the workspace was "
                    f"{'stopped' if self.fence.action == 'stop' else 'turned back inside'} "
                    f"({self.fence_replaced} so far)"
                )
        return v2, w2

    def _guarded(self, t: float, v: float, omega: float) -> tuple[float, float, int]:
        """The command the safety layer lets through at node time ``t``."""
        assert self.guard is not None
        pose = (math.nan, math.nan, math.nan)
        if self._position is not None and self._heading is not None:
            pose = (*self._position, self._heading)
        if not (math.isfinite(v) and math.isfinite(omega)):
            v, omega = 0.0, 0.0  # (the clamp says so)
        v2, w2, status = self.guard.command(t, pose, v, omega)
        if status != FREE:
            self.layer_counts[STATUS[status]] += 1
        if status == BLIND and self.due("blind"):
            self.note(
                f"safety: no scan on {self.config.safety.scan_topic} newer than "
                f"safety.scan_timeout ({self.config.safety.scan_timeout:g} s), or no pose: "
                "the robot is stopped until scans return"
            )
        elif status == STOPPED and self.due("boxed"):
            self.note("safety: no safe motion towards the command: the robot is held stopped")
        return v2, w2, status

    def clamp(self, v: float, omega: float) -> tuple[float, float]:
        """The command within the robot's limits (:func:`sourceseek.ros.safety.clamp`); a
        non-finite command is a zero, said.
        """
        if not (math.isfinite(v) and math.isfinite(omega)):
            self.note(f"non-finite command ({v!r}, {omega!r}) replaced by zero")
            return 0.0, 0.0
        out = safety.clamp(v, omega, self.limits)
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
        data = telemetry.state_row(
            t,
            value,
            v,
            w,
            enabled=self.enabled,
            safety_stop=self.safety_stop.reason is not None,
            dropout=dropout,
            latency=latency,
            step_time=step_time,
            design=self.controller.signals,
            design_names=self.controller.signal_names,
        )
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
        return telemetry.status(
            safety=self.safety_stop.reason,
            clock_stopped=self.watchdog.tripped,
            enabled=self.enabled,
            started=self.timing.t_start is not None,
            signals=self.controller.signals if sig is None else sig,
            rearms_before=None if self._diag_last is None else self._diag_last[2],
            layer=None if self.guard is None else STATUS[self.guard.status],
        )

    def diagnostic_values(self, sig: dict[str, float] | None = None) -> dict[str, Any]:
        """The numbers ``/diagnostics`` reports."""
        wall = time.monotonic()
        tm = self.timing
        rate = math.nan
        if self._diag_last is not None and wall > self._diag_last[0]:
            rate = (tm.readings - self._diag_last[1]) / (wall - self._diag_last[0])
        counters = {
            "readings": tm.readings,
            "dropout_steps": self.dropout_steps,
            "late_readings": tm.late_readings,
            "skipped_readings": tm.skipped_readings,
            "jitter_events": tm.jitter_events,
            "late_ticks": tm.late_ticks,
            "clamped_commands": self.clamped,
            "fence_replaced": self.fence_replaced,
            **{f"safety_{k}_steps": n for k, n in self.layer_counts.items()},
        }
        return telemetry.diagnostic_values(
            design=self.controller.name,
            tick=tm.tick,
            sample_time=self.dt,
            reading_rate=rate,
            latencies=self.latencies,
            counters=counters,
            rearms=int((self.controller.signals if sig is None else sig).get("rearms", 0)),
            safety=self.safety_stop.reason,
            reading_age=self.reading_age,
            sensor_delay=(self.controller.signals if sig is None else sig).get("sensor_delay"),
        )

    def _publish_diagnostics(self) -> None:
        sig = self.controller.signals  # (read once for both)
        level, message = self.status(sig)
        values = self.diagnostic_values(sig)
        self._diag_last = (time.monotonic(), self.timing.readings, int(values["rearms"]))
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
            layer=self._layer_view(),
        )
        self._markers_pub.publish(markers)
        self._record(self._markers_pub.topic_name, "visualization_msgs/msg/MarkerArray", markers)
        if self.trail.points:
            path = views.path_message(self.trail, self._frame, stamp)
            self._path_pub.publish(path)
            self._record(self._path_pub.topic_name, "nav_msgs/msg/Path", path)

    def _layer_view(self) -> tuple[str, float] | None:
        """What the safety layer did at the last step, and its keep distance (m)."""
        if self.guard is None:
            return None
        return STATUS[self.guard.status], float(self.guard.config[G_KEEP])

    def _reading_age(self) -> float:
        """How old the reading is now by its stamp, s: the transport's delay, which a design
        that pairs readings with places adds to its sensor's own. Only for stamps on the node's
        clock (an age within ``measurement_timeout``); else 0, said.
        """
        stamp = self._reading_stamp
        if stamp is None:
            return 0.0
        age = self._now() - stamp
        if 0.0 <= age <= self.config.measurement_timeout:
            self.reading_age = age
            return age
        self.reading_age = math.nan
        if self.due("stamp clock"):
            self.note(
                f"reading stamps are {age:+.3f} s off the node's clock: not on it, so their "
                "transport delay is not known (taken as 0)"
            )
        return 0.0

    def due(self, kind: str) -> bool:
        """Whether a warning of ``kind`` is due (none in the last ``WARN_EVERY`` s); if so, it
        counts as given now. Repeated conditions warn once, then as reminders, not per sample.
        """
        now = self._now()
        if now - self._warned.get(kind, -math.inf) < safety.WARN_EVERY:
            return False
        self._warned[kind] = now
        return True

    def note(self, text: str, warn: bool = True) -> None:
        if warn:  # (rclpy wants one severity per call site)
            self.warnings.append(text)
            self.get_logger().warning(text)
        else:
            self.get_logger().info(text)

    def safe_stop(self, reason: str) -> None:
        """Stop the robot and hold it stopped for ``reason`` (said once per kind of stop)."""
        self.publish_zero()
        now = self._now()
        if self.safety_stop.stop(reason, now):
            self.note(reason)
        t_start = self.timing.t_start
        t = math.nan if t_start is None else now - t_start
        self._publish_state(t, None, 0.0, 0.0, dropout=True, latency=math.nan)

    # -- services ----------
    def _srv_enable(self, request: Any, response: Any) -> Any:
        self.timing.enabled = True
        response.success, response.message = True, "enabled"
        return response

    def _srv_disable(self, request: Any, response: Any) -> Any:
        self.timing.disable()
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
        self.timing.disable()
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
