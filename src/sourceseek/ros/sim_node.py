"""The simulated robot node: the project's simulator behind ROS 2 topics.

Subscribes ``/cmd_vel``; each sample it publishes the sensor reading (none when the sample is
dropped), ``/odom`` (the pose odometry reports: heading with the robot's heading noise and drift;
the applied speeds), the true pose on ``/sim/pose`` (what motion capture would give) and
``/clock``, then holds the latest command for one sample. With a lidar in the scenario it also
publishes ``/scan`` (``sensor_msgs/LaserScan`` in ``base_scan``, at the lidar's rate, as its
driver fills it) and the scan's returns as a marker on ``/sim/scan_points``; a world with
obstacles publishes them once on ``/sim/obstacles`` (``MarkerArray``, latched). The world is
:class:`~sourceseek.sim.plant.SteppedPlant`, which is the plain simulator's loop step by step.

Two ways to keep time, both on ``/clock`` (run the controller with ``use_sim_time``):

``lockstep`` (default)
    After publishing sample ``k`` the simulator waits for the controller's command before it
    integrates to ``k + 1``: as fast as the loop goes, and the run is the plain simulator's run
    (a test holds the two together). A sample not answered within ``RESEND`` wall seconds is
    sent again (same stamps: a best-effort subscriber may have lost it, or the controller's side
    of the discovery may not be complete yet); a controller silent for ``lockstep_timeout``
    (the first sample: ``FIRST_WAIT``) is not waited for: its last command is held, and counted.
``rate``
    Free-running at ``rate`` times real time, whatever the controller does (the asynchrony of a
    real robot), from the moment the controller has answered the first sample.

Sim time 0 means "no clock yet", so the clock starts at a pre-roll (``SimNode._ros_t``).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker, MarkerArray

from ..errors import SourceseekError
from ..scenarios.scenario import Scenario
from ..sim.metrics import compute_metrics
from ..sim.plant import SteppedPlant
from .bag import CMD_TOPIC, MEASUREMENT_TOPIC, ODOM_TOPIC, POSE_TOPIC, BagWriter
from .config import COMMAND_TYPES, MEASUREMENT_TYPES, full_message_type
from .messages import make_reading, make_scan, message_class, set_pose, twist_of
from .views import obstacle_markers, scan_points_marker

SCAN_TOPIC = "/scan"
OBSTACLES_TOPIC = "/sim/obstacles"
SCAN_POINTS_TOPIC = "/sim/scan_points"


def ros_time(t: float) -> Time:
    """A time in seconds as a ROS ``Time`` message (rounded to the nanosecond)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


class SimNode(Node):
    """A scenario's world as a ROS 2 robot (see the module docstring).

    The ROS time of sample ``k`` is ``(k + 1.5) * sample_time`` (see ``run_step``'s pre-roll).

    Parameters
    ----------
    scenario
        A sampled-clock scenario with a wheeled robot.
    design
        Whose ``sample_time`` sets the simulator's sample (default: the scenario's first).
    seed, duration
        Override the scenario's.
    lockstep, rate, lockstep_timeout
        How time advances (module docstring).
    stop_within
        End the run once the robot has been within this distance (m) of the source for a
        dwell (as the metrics define it), or None to run the whole duration.
    measurement_topic, measurement_type, command_type
        The sensor's topic and message type, and ``/cmd_vel``'s type.
    bag, summary
        A new folder for a rosbag2 (MCAP) log, and a JSON file for the run's metrics.
    wait_for_controller
        Wall seconds to wait, before the first sample, for a controller to connect (then the run
        starts anyway).
    """

    PREROLL = 0.5  # sample times between the clock's start and the first sample, minus one
    RESEND = 0.25  # wall s before a lock-step sample without an answer is sent again
    FIRST_WAIT = 10.0  # wall s the first sample waits (discovery may still be completing)

    def __init__(
        self,
        scenario: Scenario,
        *,
        design: str | None = None,
        seed: int | None = None,
        duration: float | None = None,
        lockstep: bool = True,
        rate: float = 1.0,
        lockstep_timeout: float = 1.0,
        stop_within: float | None = None,
        measurement_topic: str = MEASUREMENT_TOPIC,
        measurement_type: str = "sensor_msgs/msg/Illuminance",
        command_type: str = "geometry_msgs/msg/Twist",
        bag: str | Path | None = None,
        summary: str | Path | None = None,
        wait_for_controller: float = 30.0,
        node_name: str = "sourceseek_sim",
        context: Any = None,
    ) -> None:
        if scenario.clock != "sampled":
            raise SourceseekError(
                f"scenario {scenario.name} uses the continuous clock; a "
                "robot behind ROS 2 topics runs the sampled clock (try "
                "tb3-light)"
            )
        design = design or next(iter(scenario.controllers))
        ctrl = scenario.make_controller(design)
        if ctrl.robot_kind != "unicycle":
            raise SourceseekError(f"{design} drives a holonomic point, not a wheeled robot")
        if not (math.isfinite(rate) and rate > 0):
            raise SourceseekError(f"rate must be > 0 (times real time); got {rate}")
        try:
            self.measurement_type = full_message_type(
                measurement_type, MEASUREMENT_TYPES, "measurement"
            )
            self.command_type = full_message_type(command_type, COMMAND_TYPES, "command")
        except ValueError as exc:
            raise SourceseekError(str(exc)) from None
        # the bag first: a folder that already exists must fail before a half-built node does
        self._bag = BagWriter(bag) if bag is not None else None
        super().__init__(node_name, context=context)
        self.scenario = scenario
        self.robot = scenario.robot.build()
        self.field = scenario.built_field()  # with the obstacles' shadows
        self.dt = ctrl.sample_time
        self.plant = SteppedPlant(
            self.field,
            self.robot,
            self.dt,
            duration or scenario.duration,
            plant_step=scenario.plant_step,
            noise=scenario.noise.build(),
            sensor=scenario.sensor.build(),
            seed=scenario.seed if seed is None else seed,
            obstacles=scenario.built_obstacles(),
            lidar=None if scenario.lidar is None else scenario.lidar.build(self.robot),
        )
        self.seed = scenario.seed if seed is None else seed
        self.lockstep, self.rate, self.lockstep_timeout = lockstep, rate, lockstep_timeout
        self.stop_within = stop_within
        self.measurement_topic = measurement_topic
        self.summary_path = Path(summary) if summary is not None else None
        self.command = (0.0, 0.0)
        self.n_commands = 0
        self.missed = 0  # lockstep samples the controller did not answer in time
        self.resent = 0  # samples sent again while waiting for an answer
        self._outbox: list[tuple[Any, str, str, Any]] = []
        self._log: list[tuple[float, float, float, float]] = []  # t, x, y, v applied
        # the source at every sample, once (a source position is a numerical optimisation)
        times = np.arange(self.plant.n_samples + 1) * self.dt
        self._source = np.broadcast_to(self.field.source_track(times), (times.size, 2))
        self._inside_since: float | None = None  # start of the current stay within stop_within
        self._wall0: float | None = None
        self.wait_for_controller = wait_for_controller
        self._created = time.monotonic()
        self.summary: dict[str, Any] | None = None
        qos = QoSProfile(depth=10)
        self._clock_pub = self.create_publisher(Clock, "/clock", qos)
        self._meas_cls = message_class(self.measurement_type)
        self._meas_pub: Any = self.create_publisher(self._meas_cls, measurement_topic, qos)
        self._odom_pub = self.create_publisher(Odometry, ODOM_TOPIC, qos)
        self._pose_pub = self.create_publisher(PoseStamped, POSE_TOPIC, qos)
        self._scan_pub = self._points_pub = None
        if self.plant.lidar is not None:
            self._scan_pub = self.create_publisher(LaserScan, SCAN_TOPIC, qos)
            self._points_pub = self.create_publisher(Marker, SCAN_POINTS_TOPIC, qos)
        self._obstacles_msg: MarkerArray | None = None
        if len(self.plant.obstacles):
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self._obstacles_pub = self.create_publisher(MarkerArray, OBSTACLES_TOPIC, latched)
            self._obstacles_msg = obstacle_markers(self.plant.obstacles, "map", ros_time(0.0))
            self._obstacles_pub.publish(self._obstacles_msg)
        self._cmd_sub = self.create_subscription(
            message_class(self.command_type), CMD_TOPIC, self._on_cmd, qos
        )

    # -- topics ----------
    def _record(self, topic: str, msgtype: str, stamp_ns: int, msg: Any) -> None:
        if self._bag is not None:
            self._bag.write_raw(topic, msgtype, stamp_ns, serialize_message(msg))

    def _on_cmd(self, msg: Any) -> None:
        v, w = twist_of(msg)
        self.command = (v, w)
        self.n_commands += 1
        self._record(CMD_TOPIC, self.command_type, int(round(self._ros_t() * 1e9)), msg)

    def _ros_t(self) -> float:
        return (self.plant.k + 1 + self.PREROLL) * self.dt

    def peers_ready(self) -> bool:
        """A controller has matched our sensor, odometry and clock topics and our command
        subscription (messages sent before that would be lost).
        """
        # (Humble's Subscription has no get_publisher_count: count the graph's publishers)
        cmd_count = getattr(
            self._cmd_sub, "get_publisher_count", lambda: self.count_publishers(CMD_TOPIC)
        )
        return (
            self._meas_pub.get_subscription_count() > 0
            and self._clock_pub.get_subscription_count() > 0
            and cmd_count() > 0
        )

    def publish_sample(self) -> None:
        """Read the instruments at the current sample and publish them, then the clock."""
        r = self.plant.read()
        t = self._ros_t()
        stamp, ns = ros_time(t), int(round(t * 1e9))
        x, y, th = r.pose
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id = stamp, "odom"
        odom.child_frame_id = "base_footprint"
        set_pose(odom.pose.pose, x, y, r.heading)
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = self.plant.applied
        pose = PoseStamped()
        pose.header.stamp, pose.header.frame_id = stamp, "map"
        set_pose(pose.pose, x, y, th)
        self._outbox = [
            (self._odom_pub, ODOM_TOPIC, "nav_msgs/msg/Odometry", odom),
            (self._pose_pub, POSE_TOPIC, "geometry_msgs/msg/PoseStamped", pose),
        ]
        if r.scan is not None and self._scan_pub is not None and self.plant.lidar is not None:
            scan = make_scan(LaserScan, r.scan, 0, stamp, 1.0 / self.plant.lidar.rate)
            points = scan_points_marker(r.scan.points(0), "map", stamp)
            self._outbox += [
                (self._scan_pub, SCAN_TOPIC, "sensor_msgs/msg/LaserScan", scan),
                (self._points_pub, SCAN_POINTS_TOPIC, "visualization_msgs/msg/Marker", points),
            ]
        if self.plant.k == 0 and self._obstacles_msg is not None:  # (in the bag once)
            self._record(
                OBSTACLES_TOPIC, "visualization_msgs/msg/MarkerArray", ns, self._obstacles_msg
            )
        if math.isfinite(r.value):  # a dropped sample is a message that never comes
            self._outbox.append(
                (
                    self._meas_pub,
                    self.measurement_topic,
                    self.measurement_type,
                    make_reading(self._meas_cls, r.value, stamp),
                )
            )
        for _, topic, msgtype, msg in self._outbox:
            self._record(topic, msgtype, ns, msg)
        self._outbox.append((self._clock_pub, "/clock", "", Clock(clock=stamp)))
        self._send()
        self._log.append((r.t, x, y, self.plant.applied[0]))
        if self.stop_within is not None:
            sx, sy = self._source[r.k]
            if math.hypot(x - sx, y - sy) > self.stop_within:
                self._inside_since = None
            elif self._inside_since is None:
                self._inside_since = r.t

    def _send(self) -> None:
        """Publish the current sample's messages (again, after a loss: same stamps)."""
        for pub, _, _, msg in self._outbox:
            pub.publish(msg)

    def _await_command(self, executor: Any, n_before: int, wait: float) -> bool:
        """Spin until a command newer than ``n_before`` arrives, re-sending the sample every
        ``RESEND`` s (a best-effort subscriber, or one whose side of discovery is not done,
        may have lost it); False after ``wait`` s.
        """
        now = time.monotonic()
        deadline, resend = now + wait, now + self.RESEND
        while self.n_commands == n_before and now < deadline:
            executor.spin_once(timeout_sec=0.01)
            now = time.monotonic()
            if now >= resend and self.n_commands == n_before:
                self._send()
                self.resent += 1
                resend = now + self.RESEND
        return self.n_commands != n_before

    def advance(self) -> None:
        """Hold the latest command for one sample."""
        self.plant.apply(*self.command)

    def within_for_dwell(self) -> bool:
        """Within ``stop_within`` of the source since a time at least a tenth of the run ago
        (``metrics.time_to_stay_within`` with a dwell of 10 %, kept up sample by sample).
        """
        if self._inside_since is None or len(self._log) < 2:
            return False
        t_now = self._log[-1][0]
        return t_now - self._inside_since >= 0.1 * t_now

    def _trajectory(self) -> tuple[np.ndarray, np.ndarray]:
        log = np.array(self._log)
        return log[:, 0], log[:, 1:3]

    # -- the run ----------
    def run_step(self, executor: Any) -> bool:
        """One sample of the run: publish, wait (lockstep) or pace (rate), advance. False when the
        run is over.
        """
        if self._wall0 is None:
            waited = time.monotonic() - self._created
            if not self.peers_ready() and waited < self.wait_for_controller:
                executor.spin_once(timeout_sec=0.05)
                return True
            if not self.peers_ready():
                self.get_logger().warning(f"no controller after {waited:.0f} s; starting anyway")
            # Pre-roll: start the clock half a sample before the first one, so that a timer of
            # the sample period ticks exactly once per sample whether it counts from its
            # creation (sim time 0) or from the clock's first message (rcl resets timers when
            # sim time activates).
            self._clock_pub.publish(Clock(clock=ros_time(self.PREROLL * self.dt)))
            settle = time.monotonic() + 0.3
            while time.monotonic() < settle:
                executor.spin_once(timeout_sec=0.02)
            self.n_commands = 0
            self._wall0 = time.monotonic()
        if self.plant.done or self.within_for_dwell():
            self.publish_sample()
            self.finish()
            return False
        n_before = self.n_commands
        self.publish_sample()
        if self.lockstep or self.plant.k == 0:
            # (free-running starts once the controller has answered the first sample)
            wait = (
                self.lockstep_timeout
                if self.plant.k > 0
                else max(self.lockstep_timeout, self.FIRST_WAIT)
            )
            if not self._await_command(executor, n_before, wait):
                self.missed += 1
                if self.missed == 1:
                    self.get_logger().warning(
                        f"no command within {wait:g} s of sample {self.plant.k}: holding the "
                        "last one (counted in the summary)"
                    )
            if self.plant.k == 0:
                self._wall0 = time.monotonic() - self.dt / self.rate
        else:
            deadline = self._wall0 + (self.plant.k + 1) * self.dt / self.rate
            while True:
                left = deadline - time.monotonic()
                if left <= 0:
                    break
                executor.spin_once(timeout_sec=min(left, 0.01))
        self.advance()
        return True

    def finish(self) -> dict[str, Any]:
        """The run's metrics (as the plain simulator computes them), logged and written."""
        t, pos = self._trajectory()
        v = np.array(self._log)[:, 3]
        m = compute_metrics(
            t, pos, v, self.plant.path_length, self._source[: t.size], self.scenario.metric_radius
        )
        self.summary = {
            "scenario": self.scenario.name,
            "seed": self.seed,
            "samples": len(t),
            "sim_time": float(t[-1]),
            "wall_time": time.monotonic() - (self._wall0 or time.monotonic()),
            "commands": self.n_commands,
            "missed_commands": self.missed,
            "resent_samples": self.resent,
            "metrics": m.as_dict(),
        }
        if self.summary_path is not None:
            self.summary_path.parent.mkdir(parents=True, exist_ok=True)
            self.summary_path.write_text(json.dumps(self.summary, indent=2))
        self.get_logger().info(
            f"{self.scenario.name}: {len(t)} samples, {t[-1]:.1f} s sim in "
            f"{self.summary['wall_time']:.1f} s wall; time to source "
            f"{m.time_to_source_s}, final distance {m.final_distance_m:.4f} m"
        )
        return self.summary

    def destroy_node(self) -> None:
        if self._bag is not None:
            self._bag.close()
        super().destroy_node()
