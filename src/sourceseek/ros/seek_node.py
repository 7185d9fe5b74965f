"""The controller node: the same :class:`~sourceseek.controllers.base.Controller` the simulator
runs, driven by a timer on the node's clock, reading a sensor topic and publishing ``/cmd_vel``.

One step per tick of a timer at the design's sample time (sim time honoured). A tick uses the
reading that arrived since the last step; if none has arrived yet the step waits for it up to
``wait_fraction`` of a sample (so a sensor publishing at the controller's rate, in any phase, is
used in the sample it belongs to, and a simulator in lock-step with the clock gives the same run
as the plain simulator). With no reading by the next tick, that step is a dropout: the design
predicts and its command continues.

Safety: no valid reading (or, with a pose topic, no pose) for ``measurement_timeout`` seconds, or
a non-finite reading, stops the robot (zero Twist every tick, a warning), and the controller is
frozen until data returns; every command is clamped to the robot's limits and checked finite; a
zero Twist goes out on disable, SIGINT, SIGTERM and node destruction.
"""

from __future__ import annotations

import math
import re
import time
from collections import deque
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType, JumpThreshold
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from std_srvs.srv import Trigger

from ..bag import BagWriter
from ..errors import SourceseekError
from ..robots import drive_command
from .config import SeekConfig
from .messages import make_twist, message_class, pose_of, reading_of, unwrap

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


class SeekNode(Node):
    """The source-seeking controller as a ROS 2 node (see the module docstring).

    Parameters
    ----------
    config
        The validated parameter file (:func:`sourceseek.ros.config.load_seek_config`).
    bag
        A new folder to log ``/cmd_vel``, the measurement, the pose and the state topic to
        (rosbag2, MCAP), or None. Stamps are the node's clock; when it jumps back (a
        restarted simulator) the next run goes to a new bag, ``<bag>-2``, ``<bag>-3``, ...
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

    def __init__(
        self, config: SeekConfig, *, bag: str | Path | None = None, context: Any = None
    ) -> None:
        # the bag first: a folder that already exists must fail before a half-built node does
        self._bag_base = Path(bag) if bag is not None else None
        self._runs = 1
        self._bag = BagWriter(bag) if bag is not None else None
        super().__init__(
            config.node_name,
            context=context,
            parameter_overrides=[
                Parameter("use_sim_time", Parameter.Type.BOOL, config.use_sim_time)
            ],
        )
        self.config = config
        self.controller = config.make_controller()
        self.dt = self.controller.sample_time
        self.limits = config.robot.limits()
        self.objective = config.objective_field()
        self.offset = config.robot.sensor_offset
        self.fence = config.fence.build() if config.fence is not None else None
        self.fence_replaced = 0  # commands the fence replaced, over the node's life
        self._last_fence_warn = -math.inf
        self._position: tuple[float, float] | None = None
        self.signal_names = NODE_SIGNALS + tuple(self.controller.signal_names)
        self.warnings: deque[str] = deque(maxlen=100)  # the latest, for tests and tools
        self.late_ticks = 0
        self._last_late_warn = -math.inf
        self.enabled = config.start_enabled
        self._reading_wall = math.nan  # perf_counter at the latest reading's receipt
        self._safety: str | None = None
        self._safety_kind: str | None = None
        self._last_warn = -math.inf
        self._new_run()
        self._cmd_type = message_class(config.command.type)

        # the timer first: under sim time it is then aligned with the clock's first ticks
        self._timer = self.create_timer(self.dt, self._on_tick)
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
        m = config.measurement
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
        self.create_service(Trigger, "~/enable", self._srv_enable)
        self.create_service(Trigger, "~/disable", self._srv_disable)
        self.create_service(Trigger, "~/reset", self._srv_reset)
        source = m.topic if self.objective is None else f"objective at {config.pose.topic}"
        self.get_logger().info(
            f"{self.controller.name} at {1 / self.dt:g} Hz: {source} -> {config.command.topic}; "
            f"limits |v| <= {self.limits[2]:g} m/s, |omega| <= {self.limits[3]:g} rad/s"
        )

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
        header = getattr(msg, "header", None)
        if header is None:
            return False
        ns = header.stamp.sec * 1_000_000_000 + header.stamp.nanosec
        if ns != 0 and self._last_stamp.get(key) == ns:
            return True
        self._last_stamp[key] = ns
        return False

    def _on_measurement(self, msg: Any) -> None:
        wall = time.perf_counter()
        if self._duplicate("measurement", msg):
            return
        self._record(self.config.measurement.topic, self.config.measurement.type, msg)
        m = self.config.measurement
        try:
            value = m.scale * reading_of(msg) + m.offset
        except (TypeError, ValueError, OverflowError):
            value = math.nan
        self._take_reading(value, wall)

    def _on_pose(self, msg: Any) -> None:
        wall = time.perf_counter()
        if self._duplicate("pose", msg):
            return
        self._record(self.config.pose.topic, self.config.pose.type, msg)
        x, y, yaw = pose_of(msg)
        if not all(math.isfinite(v) for v in (x, y, yaw)):
            return  # a bad pose is no pose
        self._heading = unwrap(self._heading, yaw)
        self._position = (x, y)
        self._fresh_pose = True
        self._last_pose = self._now()
        if self.objective is not None:  # the pose is the measurement
            th = self._heading
            px, py = x + self.offset * math.cos(th), y + self.offset * math.sin(th)
            self._take_reading(float(self.objective.value((px, py))), wall)
        else:
            self._maybe_resolve_pending()

    def _take_reading(self, value: float, wall: float) -> None:
        self._reading, self._reading_wall = value, wall
        if not math.isfinite(value):
            self._fresh_reading = False
            self._pending = None
            self._safe_stop(
                f"non-finite measurement ({value!r}) on "
                f"{self.config.measurement.topic}: robot stopped until valid "
                "readings return"
            )
            return
        self._fresh_reading = True
        self._last_valid = self._now()
        self._maybe_resolve_pending()

    def _ready(self) -> bool:
        pose_ok = self.config.pose.topic is None or self._fresh_pose
        return self._fresh_reading and pose_ok

    def _maybe_resolve_pending(self) -> None:
        if self._pending is None or not self._ready() or not self.enabled:
            return
        if self._now() - self._pending <= self.config.wait_fraction * self.dt:
            t, self._pending = self._pending, None
            self._step(t)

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
            if now - self._last_late_warn >= WARN_EVERY:
                self._last_late_warn = now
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
        if self._safety is not None:
            self._note(f"valid data again: {self.controller.name} resumes", warn=False)
            self._safety = self._safety_kind = None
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
        begin = time.perf_counter()
        cmd = self.controller.step(t - self._t_start, value, self._heading)
        v, w = self._fenced(cmd.v, cmd.omega)
        v, w = self.clamp(v, w)
        self._publish(v, w)
        end = time.perf_counter()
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
            now = self._now()
            if now - self._last_fence_warn >= WARN_EVERY:  # not once per sample
                self._last_fence_warn = now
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
            return drive_command(v, omega, r, sep, vmax, wmax, 0.0)[:2]
        return max(-vmax, min(vmax, v)), max(-wmax, min(wmax, omega))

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
        self._pending = None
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
        self._pending = None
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
