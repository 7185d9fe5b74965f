"""The compiled closed loop shared by every design (the hot path of every simulation).

Each design compiles its own copy through a three-line wrapper in :mod:`sourceseek.sim.runners`,
which passes its kernels to :func:`closed_loop`; the wrapper's signature holds only arrays and
numbers, so numba can cache it across processes, which it cannot do for a function taking
functions (the cache rule of :mod:`sourceseek.kernels`).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import inline_kernel, kernel
from ..kernels import S_BEARING, S_GAP, S_GUARD, S_OMEGA, S_V, SC_N, SCAN_HEAD, XC_SIZE
from ..safety.barrier import (
    BLIND,
    CHANGED,
    G_ON,
    NO_SAFETY,
    SAFETY,
    STOPPED,
    guard_buffer,
    safe_command,
)
from ..world.fence import FENCE_CONFIG, NO_FENCE, fence_command
from ..world.fields import field_value_kernel
from ..world.lidar import L_LOGEVERY, L_ON, L_PERIOD, LIDAR, NO_LIDAR, cast_scan, scan_buffer
from ..world.obstacles import NO_OBSTACLES
from ..world.robots import (
    PATH,
    R_DIFF,
    R_DRIFT,
    R_FOOT,
    R_HEAD_STD,
    R_LAG,
    R_OFFSET,
    R_QUANT,
    R_RADIUS,
    R_SEP,
    R_VMAX,
    R_WMAX,
    ROBOT,
    THETA,
    X,
    Y,
    advance_held,
    drive_command,
    rotate,
)
from ..world.sensors import (
    S_DECAY,
    S_MAX,
    S_MIN,
    S_PERIOD,
    S_POS_STD,
    S_QUANT,
    S_RISE,
    SENSOR,
    respond,
    sense,
    sensor_value,
    sensor_work,
)

# Logged by the loop for every design: time, plant state, applied command (after the fence and
# the robot's limits), true field value; then what only a wheeled robot has: the controller's
# command, how many samples each limit of the robot's driver (and the fence) was active
# (cumulative), the heading the controller was given, among obstacles the contacts begun so
# far, the time of the first (NaN: none yet) and the least clearance so far (m; inf: none), and
# the samples the safety layer changed the command in, stopped the robot in (no safe motion),
# and stopped it for want of a fresh scan (cumulative).
BASE_SIGNALS = ("t", "x", "y", "theta", "path_length", "v", "omega", "f")
WHEELED_SIGNALS = (
    "v_cmd",
    "omega_cmd",
    "limit_speed",
    "limit_turn",
    "limit_wheel",
    "truncated",
    "heading_measured",
    "fence",
    "contacts",
    "first_contact_t",
    "min_clearance",
    "safety_changed",
    "safety_stopped",
    "safety_blind",
)
LOGGED = BASE_SIGNALS + WHEELED_SIGNALS
N_BASE = len(LOGGED)


@inline_kernel
def _sensor(spec, x, y, th, offset, t):
    """Field value at the sensor, mounted ``offset`` m ahead of the wheel axle's centre."""
    if offset != 0.0:
        x, y = x + offset * math.cos(th), y + offset * math.sin(th)
    return field_value_kernel(spec, x, y, t)


@kernel
def _measure(spec, x, y, th, offset, t, noise, hold):
    """What the continuous-time law sees: field plus noise, or the last valid reading when the
    sample is dropped (the sampled parts of the controller get the NaN itself).
    """
    if noise != noise:
        return hold
    return _sensor(spec, x, y, th, offset, t) + noise


@kernel
def _plant_rhs(holonomic, c, s, u1, u2):
    """Unicycle ``(v, omega)`` at heading ``(cos θ, sin θ) = (c, s)``, or a holonomic point's
    ``(vx, vy)``.
    """
    if holonomic:
        return u1, u2, 0.0, math.sqrt(u1 * u1 + u2 * u2)
    return u1 * c, u1 * s, u2, abs(u1)


@kernel
def _axpy(a, x, y):
    """``y + a x`` for the 4-tuples of continuous controller states."""
    return (y[0] + a * x[0], y[1] + a * x[1], y[2] + a * x[2], y[3] + a * x[3])


# Indices into the loop's settings array (see loop_config).
(C_T0, C_N, C_DT, C_NSUB, C_CONT, C_LOGEVERY, C_HOLO, C_LOGCTRL) = range(8)
C_ROBOT = 8  # Robot.kernel_config(): robots.ROBOT
C_SENSOR = C_ROBOT + ROBOT.size  # SensorModel.kernel_config(): sensors.SENSOR
C_FENCE = C_SENSOR + SENSOR.size  # Fence.kernel_config(): fence.FENCE_CONFIG
C_LIDAR = C_FENCE + FENCE_CONFIG  # Lidar.kernel_config(): lidar.LIDAR
C_SAFETY = C_LIDAR + LIDAR.size  # SafetyLayer.kernel_config(): barrier.SAFETY
C_OBSTACLES = C_SAFETY + SAFETY.size  # Obstacles.kernel_config() (its length varies): last
N_CFG = C_OBSTACLES


# Inlined (at numba IR level) into each design's wrapper: a real call would pass the design's
# kernels as run-time pointers, which numba cannot cache, so every process would compile it again.
@inline_kernel
def closed_loop(
    init,
    sample,
    command,
    deriv,
    log,
    cp,
    spec,
    start,
    cfg,
    noise,
    out,
    scans,
    s,
    xc_arr,
    ring,
    row,
    scan,
    guard,
):
    """Run the loop; fill ``out`` (rows: every ``log_every``-th sample and the final one).

    ``cfg`` holds the settings (:func:`loop_config`), ``noise`` one row per controller sample:
    measurement noise (NaN = dropout), sensor position noise x, y, heading noise. A holonomic
    plant reads the command as ``(vx, vy)``. The fine-step state lives in scalars and 4-tuples,
    not arrays, so that the compiler keeps it in registers: this loop is where a run spends its
    time. The robot's limits and lag and the sensor's processing act in the sampled clock only
    (``sim.simulate`` refuses them in the continuous one). A lidar scans at the first sample
    at or after each of its scan times; every ``log_every``-th scan is copied into a row of
    ``scans`` while rows remain. The safety layer (when on) acts on the held command after
    the fence, on the latest scan, as the ROS node's does on ``/scan``. ``s, xc_arr, ring, row,
    scan, guard`` are the work arrays of :func:`loop_work`: the loop allocates nothing.
    """
    t0, n_samples, dt, n_sub = cfg[C_T0], int(cfg[C_N]), cfg[C_DT], int(cfg[C_NSUB])
    continuous, log_every, holo = cfg[C_CONT] > 0.0, int(cfg[C_LOGEVERY]), cfg[C_HOLO] > 0.0
    n_log = row.shape[0] if cfg[C_LOGCTRL] > 0.0 else 0  # batches keeping only metrics skip it
    rb, sb = C_ROBOT, C_SENSOR
    offset, diff = cfg[rb + R_OFFSET], cfg[rb + R_DIFF] > 0.0
    tau, head_std, drift = cfg[rb + R_LAG], cfg[rb + R_HEAD_STD], cfg[rb + R_DRIFT]
    s_quant, s_min, s_max = cfg[sb + S_QUANT], cfg[sb + S_MIN], cfg[sb + S_MAX]
    period, pos_std = int(cfg[sb + S_PERIOD]), cfg[sb + S_POS_STD]  # (the delay: ring's size)
    rise, decay = cfg[sb + S_RISE], cfg[sb + S_DECAY]
    lagging = rise > 0.0 or decay > 0.0
    value = 0.0
    init(cp, s, xc_arr, t0, start[THETA])
    x, y, th, path = start[X], start[Y], start[THETA], start[PATH]
    h = dt / n_sub
    lag = math.exp(-h / tau) if tau > 0.0 else 0.0
    v_act, w_act = 0.0, 0.0  # the wheels' actual body speeds (first-order lag)
    n_lim_v, n_lim_w, n_lim_wheel, n_trunc, n_fence = 0.0, 0.0, 0.0, 0.0, 0.0
    foot = cfg[rb + R_FOOT]
    touching, n_contacts, t_contact, least = False, 0.0, np.nan, np.inf
    gap_end = np.nan  # the clearance where the last sample ended, when it was found
    # The continuous-time law between samples sees the last valid reading; before the first one
    # the controllers gate their command off, so the 0 here never moves the robot.
    hold = 0.0
    lidar = cfg[C_LIDAR + L_ON] > 0.0 and not continuous
    scan_period, scan_every = cfg[C_LIDAR + L_PERIOD], int(cfg[C_LIDAR + L_LOGEVERY])
    j_scan = 0  # scans taken
    safe = lidar and cfg[C_SAFETY + G_ON] > 0.0
    n_changed, n_stopped, n_blind = 0.0, 0.0, 0.0
    r = 0
    for k in range(n_samples + 1):
        t = t0 + k * dt
        if lidar and t - t0 >= j_scan * scan_period - 1e-9:
            cast_scan(cfg, C_LIDAR, C_OBSTACLES, x, y, th, t, j_scan, scan)
            if j_scan % scan_every == 0 and j_scan // scan_every < scans.shape[0]:
                for i in range(SCAN_HEAD + int(scan[SC_N])):
                    scans[j_scan // scan_every, i] = scan[i]
            # a controller slower than the lidar sees each sample's latest scan
            j_scan = int(math.floor((t - t0) / scan_period + 1e-9)) + 1
        nz = noise[k, 0]  # one sensor sample per controller sample, held until the next
        if lagging or k % period == 0:  # (a response integrates the field every sample)
            value = sensor_value(spec, x, y, th, t, offset, pos_std, noise[k, 1], noise[k, 2])
            if lagging:
                value = respond(ring, value, dt, rise, decay)
        if k % period == 0:
            # k // period: readings so far (not a counter: its literal 0 would compile twice)
            meas = sense(value, nz, s_quant, s_min, s_max, ring, k // period)
        else:
            meas = np.nan  # no new reading from a slower sensor: the controller predicts
        if meas == meas:
            hold = meas
        th_meas = th + head_std * noise[k, 3] + drift * (t - t0)
        sample(cp, s, xc_arr, t, meas, th_meas, not continuous)
        # a sample may start, advance or clamp the controller's continuous states
        xc = (xc_arr[0], xc_arr[1], xc_arr[2], xc_arr[3])
        if continuous:
            v_cmd, w_cmd = command(cp, s, xc, t, hold)
        else:
            v_cmd, w_cmd = s[S_V], s[S_OMEGA]
        v, w = v_cmd, w_cmd
        if not continuous:  # the workspace fence acts on the held command, before the driver
            v, w, fh = fence_command(cfg, C_FENCE, x, y, th, v, w, dt)
            n_fence += fh
        if safe:
            v, w, status, gap, bearing = safe_command(
                cfg, C_SAFETY, scan, guard, t, x, y, th, v_act, w_act, v, w
            )
            n_changed += status == CHANGED
            n_stopped += status == STOPPED
            n_blind += status == BLIND
            s[S_GUARD], s[S_GAP], s[S_BEARING] = status, gap, bearing
        if diff:
            v, w, lv, lw, lwh, tr = drive_command(
                v,
                w,
                cfg[rb + R_RADIUS],
                cfg[rb + R_SEP],
                cfg[rb + R_VMAX],
                cfg[rb + R_WMAX],
                cfg[rb + R_QUANT],
            )
            n_lim_v += lv
            n_lim_w += lw
            n_lim_wheel += lwh
            n_trunc += tr
        if safe and s[S_GUARD] != 0.0:  # the design dead-reckons from what the robot was given
            s[S_V], s[S_OMEGA] = v, w
        if k % log_every == 0 or k == n_samples:
            out[r, 0] = t
            out[r, 1] = x
            out[r, 2] = y
            out[r, 3] = th
            out[r, 4] = path
            out[r, 5] = v
            out[r, 6] = w
            out[r, 7] = field_value_kernel(spec, x, y, t)
            out[r, 8] = v_cmd
            out[r, 9] = w_cmd
            out[r, 10] = n_lim_v
            out[r, 11] = n_lim_w
            out[r, 12] = n_lim_wheel
            out[r, 13] = n_trunc
            out[r, 14] = th_meas
            out[r, 15] = n_fence
            out[r, 16] = n_contacts
            out[r, 17] = t_contact
            out[r, 18] = least
            out[r, 19] = n_changed
            out[r, 20] = n_stopped
            out[r, 21] = n_blind
            if n_log > 0:
                log(cp, s, xc_arr, row)
                for i in range(n_log):
                    out[r, N_BASE + i] = row[i]
            r += 1
        if k == n_samples:
            break
        if not continuous:
            if holo:  # constant velocity: exact
                x, y, path = x + dt * v, y + dt * w, path + dt * math.sqrt(v * v + w * w)
                continue
            x, y, th, path, v_act, w_act, touching, begun, first, gap, gap_end = advance_held(
                x,
                y,
                th,
                path,
                v_act,
                w_act,
                v,
                w,
                h,
                n_sub,
                lag,
                tau > 0.0,
                cfg,
                C_OBSTACLES,
                foot,
                touching,
                gap_end,
            )
            if begun > 0 and n_contacts == 0.0:
                t_contact = t + (first + 1) * h
            n_contacts += begun
            least = min(least, gap)
            continue
        # the heading's cosine and sine once per sample, then rotated by each stage's and
        # step's small turn (robots.rotate): no library sine or cosine in the fine steps
        ct, st = math.cos(th), math.sin(th)
        for j in range(n_sub):
            tj = t + j * h
            tmid = t + (j + 0.5) * h
            # The design's kernels are called here directly, not through a helper: numba can
            # cache a loop that calls function arguments, not one that passes them on.
            y1 = _measure(spec, x, y, th, offset, tj, nz, hold)
            v1, w1 = command(cp, s, xc, tj, y1)
            a1, b1, c1, d1 = _plant_rhs(holo, ct, st, v1, w1)
            e1 = deriv(cp, s, xc, tj, y1)
            x2, y2, th_2 = x + 0.5 * h * a1, y + 0.5 * h * b1, th + 0.5 * h * c1
            xc2 = _axpy(0.5 * h, e1, xc)
            y2m = _measure(spec, x2, y2, th_2, offset, tmid, nz, hold)
            v2, w2 = command(cp, s, xc2, tmid, y2m)
            c2_, s2_ = rotate(ct, st, 0.5 * h * c1)
            a2, b2, c2, d2 = _plant_rhs(holo, c2_, s2_, v2, w2)
            e2 = deriv(cp, s, xc2, tmid, y2m)
            x3, y3, th_3 = x + 0.5 * h * a2, y + 0.5 * h * b2, th + 0.5 * h * c2
            xc3 = _axpy(0.5 * h, e2, xc)
            y3m = _measure(spec, x3, y3, th_3, offset, tmid, nz, hold)
            v3, w3 = command(cp, s, xc3, tmid, y3m)
            c3_, s3_ = rotate(ct, st, 0.5 * h * c2)
            a3, b3, c3, d3 = _plant_rhs(holo, c3_, s3_, v3, w3)
            e3 = deriv(cp, s, xc3, tmid, y3m)
            x4, y4, th_4 = x + h * a3, y + h * b3, th + h * c3
            xc4 = _axpy(h, e3, xc)
            y4m = _measure(spec, x4, y4, th_4, offset, tj + h, nz, hold)
            v4, w4 = command(cp, s, xc4, tj + h, y4m)
            c4_, s4_ = rotate(ct, st, h * c3)
            a4, b4, c4, d4 = _plant_rhs(holo, c4_, s4_, v4, w4)
            e4 = deriv(cp, s, xc4, tj + h, y4m)
            k6 = h / 6.0
            x += k6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
            y += k6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            turn = k6 * (c1 + 2.0 * c2 + 2.0 * c3 + c4)
            th += turn
            ct, st = rotate(ct, st, turn)
            path += k6 * (d1 + 2.0 * d2 + 2.0 * d3 + d4)
            xc = _axpy(k6, _axpy(2.0, e2, _axpy(2.0, e3, _axpy(1.0, e4, e1))), xc)
        for i in range(XC_SIZE):
            xc_arr[i] = xc[i]
    return r


def loop_work(
    n_state: int, n_log: int, delay: int, beams: int = 0
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The arrays :func:`closed_loop` works in: the design's discrete state, its continuous
    state, the sensor's (its response, the readings waiting out its ``delay``), one row of the
    design's log, the
    latest scan of a lidar of at most ``beams`` beams (layout ``kernels.SCAN``), and the safety
    layer's work array for it.
    """
    scan = scan_buffer(beams)
    ring = sensor_work(delay)
    return np.zeros(n_state), np.zeros(XC_SIZE), ring, np.zeros(n_log), scan, guard_buffer(beams)


NO_SCANS = np.zeros((0, 0))  # the kept scans of a run with no lidar


def loop_config(
    t0: float,
    n_samples: int,
    dt: float,
    n_sub: int,
    continuous: bool,
    log_every: int,
    robot: np.ndarray,
    sensor: np.ndarray,
    holonomic: bool = False,
    log_controller: bool = True,
    fence: np.ndarray | None = None,
    obstacles: np.ndarray | None = None,
    lidar: np.ndarray | None = None,
    safety: np.ndarray | None = None,
) -> np.ndarray:
    """The settings of :func:`closed_loop` in one array (indices ``C_*``), so that every design's
    wrapper keeps one short, stable signature. ``robot``, ``sensor``, ``fence`` and
    ``obstacles``, ``lidar`` and ``safety`` are the models' ``kernel_config()``.
    """
    head = [
        t0,
        n_samples,
        dt,
        n_sub,
        1.0 if continuous else 0.0,
        log_every,
        1.0 if holonomic else 0.0,
        1.0 if log_controller else 0.0,
    ]
    walls = NO_OBSTACLES if obstacles is None else obstacles
    cfg = np.concatenate(
        [
            head,
            robot,
            sensor,
            NO_FENCE if fence is None else fence,
            NO_LIDAR if lidar is None else lidar,
            NO_SAFETY if safety is None else safety,
            walls,
        ]
    )
    assert cfg.size == N_CFG + walls.size
    return cfg.astype(float)
