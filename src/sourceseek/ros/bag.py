"""rosbag2 logs with MCAP storage (via ``rosbags``, pure Python: no ROS 2 install needed).

:class:`BagWriter` is the one writer behind every ``--bag DIR``: the ROS 2 nodes hand it the CDR
bytes rclpy already serialised; :func:`write_run_bag` turns a simulated run into the same topics
and types the nodes log, so a bag from ``sourceseek run`` and one from a robot open side by side
in Foxglove, PlotJuggler or ``ros2 bag``.
"""

from __future__ import annotations

import math
import os
import time
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from ..errors import SourceseekError

# The topics every sourceseek bag uses (the nodes' defaults).
CMD_TOPIC = "/cmd_vel"
MEASUREMENT_TOPIC = "/light"
ODOM_TOPIC = "/odom"
POSE_TOPIC = "/sim/pose"
STATE_TOPIC = "/sourceseek_seek/state"
# The file on disk is brought up to date at least this often (s of wall time): after a crash
# (kill -9, power) at most this much of a bag is lost, and `sourceseek bag reindex` recovers it.
FLUSH_EVERY = 1.0


def _typestore():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


class BagWriter:
    """A rosbag2 (MCAP) being written; topics are added on first use.

    Parameters
    ----------
    path
        The bag's folder; it must not exist yet (rosbag2 refuses to overwrite).
    """

    def __init__(self, path: str | Path) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.path = Path(path)
        if self.path.exists():
            raise SourceseekError(
                f"bag folder {str(self.path)!r} already exists; give a new "
                "folder (rosbag2 never overwrites a bag)"
            )
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.typestore = _typestore()
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._open = True
        self._writer.open()
        self._connections: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        self._flushed = time.monotonic()

    def _connection(self, topic: str, msgtype: str):
        conn = self._connections.get(topic)
        if conn is None:
            conn = self._writer.add_connection(topic, msgtype, typestore=self.typestore)
            self._connections[topic] = conn
            self.counts[topic] = 0
        return conn

    def write_raw(self, topic: str, msgtype: str, stamp_ns: int, data: bytes) -> None:
        """Append one message already serialised as CDR (what rclpy's ``serialize_message``
        gives).
        """
        self._writer.write(self._connection(topic, msgtype), int(stamp_ns), data)
        self.counts[topic] += 1
        if time.monotonic() - self._flushed >= FLUSH_EVERY:
            self.flush()

    def flush(self) -> None:
        """Close the pending MCAP chunk and push the file to disk, so that a crash loses only
        what came after (the chunk is the unit an MCAP reader recovers).
        """
        self._flushed = time.monotonic()
        storage = getattr(self._writer, "storage", None)
        chunk = getattr(storage, "chunk", None)
        if storage is None or chunk is None or not hasattr(storage, "close_chunk"):
            return  # another storage than rosbags' MCAP writer: its own buffering applies
        if chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()
        os.fsync(storage.bio.fileno())

    def write(self, topic: str, msgtype: str, stamp_ns: int, msg: Any) -> None:
        """Append one ``rosbags`` message object."""
        self.write_raw(topic, msgtype, stamp_ns, self.typestore.serialize_cdr(msg, msgtype))

    def close(self) -> None:
        if self._open:
            self._writer.close()
            self._open = False

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()


def reindex_bag(path: str | Path, out: str | Path) -> dict[str, int]:
    """Recover a bag whose writer was killed (no MCAP summary, no ``metadata.yaml``): every
    message in its complete chunks is written to a new, complete bag at ``out`` (the original
    is left as it is). Returns the message count per topic.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    path = Path(path)
    files = sorted(path.glob("*.mcap")) if path.is_dir() else [path]
    if not files or not files[0].is_file():
        raise SourceseekError(f"no .mcap file in {str(path)!r}")
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    with BagWriter(out) as bag, files[0].open("rb") as fh:
        try:
            for rec in StreamReader(fh).records:
                if isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    channels[rec.id] = (rec.topic, schemas.get(rec.schema_id, ""))
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    topic, msgtype = channels[rec.channel_id]
                    bag.write_raw(topic, msgtype, rec.log_time, bytes(rec.data))
        except (McapError, EOFError, ValueError, OSError):
            pass  # the crash cut the file here: everything before is recovered
        counts = dict(bag.counts)
    return counts


def read_bag(path: str | Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message of a bag, by topic: ``[(stamp_ns, message), ...]`` (deserialised)."""
    from rosbags.rosbag2 import Reader

    ts = _typestore()
    out: dict[str, list[tuple[int, Any]]] = {}
    with Reader(Path(path)) as reader:
        for conn, stamp, raw in reader.messages():
            out.setdefault(conn.topic, []).append((stamp, ts.deserialize_cdr(raw, conn.msgtype)))
    return out


class _Msgs:
    """Builders of the few message types sourceseek logs, from plain numbers."""

    def __init__(self, ts: Any) -> None:
        self.t = ts.types

    def time(self, t: float):
        sec = math.floor(t)
        return self.t["builtin_interfaces/msg/Time"](
            sec=int(sec), nanosec=int(round((t - sec) * 1e9))
        )

    def header(self, t: float, frame: str):
        return self.t["std_msgs/msg/Header"](stamp=self.time(t), frame_id=frame)

    def vector(self, x: float = 0.0, y: float = 0.0, z: float = 0.0):
        return self.t["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def twist(self, v: float, w: float):
        return self.t["geometry_msgs/msg/Twist"](
            linear=self.vector(v), angular=self.vector(0, 0, w)
        )

    def pose(self, x: float, y: float, theta: float):
        T = self.t
        q = T["geometry_msgs/msg/Quaternion"](
            x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2)
        )
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0), orientation=q
        )

    def odometry(self, t: float, x: float, y: float, theta: float, v: float, w: float):
        T = self.t
        cov = np.zeros(36)
        return T["nav_msgs/msg/Odometry"](
            header=self.header(t, "odom"),
            child_frame_id="base_footprint",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=self.pose(x, y, theta), covariance=cov
            ),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=self.twist(v, w), covariance=cov.copy()
            ),
        )

    def pose_stamped(self, t: float, x: float, y: float, theta: float):
        return self.t["geometry_msgs/msg/PoseStamped"](
            header=self.header(t, "map"), pose=self.pose(x, y, theta)
        )

    def illuminance(self, t: float, value: float):
        return self.t["sensor_msgs/msg/Illuminance"](
            header=self.header(t, "light_sensor"), illuminance=float(value), variance=0.0
        )

    def state(self, names: list[str], values: np.ndarray):
        T = self.t
        dim = T["std_msgs/msg/MultiArrayDimension"](
            label=",".join(names), size=len(names), stride=len(names)
        )
        return T["std_msgs/msg/Float64MultiArray"](
            layout=T["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0),
            data=np.asarray(values, dtype=np.float64),
        )


def write_run_bag(run: Any, path: str | Path, time_offset: float = 0.0) -> dict[str, int]:
    """Write a simulated run (:class:`~sourceseek.sim.results.RunResult`) as the topics the ROS 2
    nodes log: ``/cmd_vel`` (the controller's command), ``/light`` (the reading it got, where
    it got one), ``/odom`` (the pose and applied speeds), ``/sim/pose`` (the true pose) and the
    state topic (every internal signal, names in the layout's label). Returns message counts.
    """
    s = run.signals
    if "omega" not in s:
        raise SourceseekError(
            f"{run.controller} commands a holonomic point; a bag holds "
            "wheeled-robot topics (/cmd_vel, /odom) only"
        )
    heading = s.get("heading_measured", s["theta"])
    skip = {"t", "x", "y", "theta", "path_length", "v", "omega", "f"}
    names = [n for n in s if n not in skip]
    state = np.column_stack([s[n] for n in names])
    with BagWriter(path) as bag:
        m = _Msgs(bag.typestore)
        for i, t in enumerate(s["t"]):
            tt = float(t) + time_offset
            ns = int(round(tt * 1e9))
            bag.write(
                CMD_TOPIC,
                "geometry_msgs/msg/Twist",
                ns,
                m.twist(s.get("v_cmd", s["v"])[i], s.get("omega_cmd", s["omega"])[i]),
            )
            y = s["measurement"][i] if "measurement" in s else math.nan
            if math.isfinite(y):
                bag.write(
                    MEASUREMENT_TOPIC, "sensor_msgs/msg/Illuminance", ns, m.illuminance(tt, y)
                )
            bag.write(
                ODOM_TOPIC,
                "nav_msgs/msg/Odometry",
                ns,
                m.odometry(tt, s["x"][i], s["y"][i], heading[i], s["v"][i], s["omega"][i]),
            )
            bag.write(
                POSE_TOPIC,
                "geometry_msgs/msg/PoseStamped",
                ns,
                m.pose_stamped(tt, s["x"][i], s["y"][i], s["theta"][i]),
            )
            bag.write(STATE_TOPIC, "std_msgs/msg/Float64MultiArray", ns, m.state(names, state[i]))
        return dict(bag.counts)
