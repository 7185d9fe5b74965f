"""The kernel contract: what every design's compiled core provides, and what the loop may rely
on. A leaf module: the designs (``designs/``) and the simulator (``sim/loop.py``,
``sim/runners.py``) both import it, and it imports neither.

A design is a set of numba kernels on plain arrays (``p`` packed parameters, ``s`` discrete
state, ``xc`` continuous state):

``init(p, s, xc, t0, heading0)``
    Reset every state for a run starting at ``t0`` with the robot's heading ``heading0``; the
    first valid measurement starts the filters (so ``init`` needs none).
``sample(p, s, xc, t, y, heading, held)``
    One controller sample at time ``t``: measurement ``y`` (NaN/inf = dropout) and the robot's
    heading (NaN: not measured). With ``held`` true (sampled clock: a robot) it computes the
    command, stores it in ``s[S_V]``, ``s[S_OMEGA]`` and advances the discrete-time states
    ``xc``; with ``held`` false (continuous clock: the paper's Simulink runs) it only runs the
    sampled parts (the GEKF) and ``xc`` is integrated by the simulator through ``deriv``.
``command(p, s, xc, t, y) -> (v, omega)``
    The instantaneous command of the continuous-time law.
``deriv(p, s, xc, t, y) -> (4 floats)``
    Time derivatives of the continuous states.
``log(p, s, xc, row)``
    Write the design's logged signals (named by ``Controller.signal_names``) into ``row``.

**The scan.** With a lidar on the robot, the loop keeps its latest scan in a buffer of the
layout ``SCAN`` (when it was taken, the robot's pose then, ``base_scan``'s place on the robot,
the beams' angles and count, the message's range fields, then the ranges, as the driver
publishes them): a kernel that acts on the command after the design (a safety filter) reads
it there, as a ROS node reads ``/scan``. Such a layer writes its report into the front of the
design's state (``S_GUARD``, ``S_GAP``, ``S_BEARING``; a design that reads them initialises
them to "nothing near": 0, inf, NaN), and, when it changed the command, the command the wheels
get (the layer's, through the driver) into ``s[S_V]``, ``s[S_OMEGA]``, so that a design that
dead-reckons from its held command integrates what the robot did. Before a sample, a caller
that knows how old the reading is (from its stamp) writes that into ``S_AGE``.

``xc`` always has ``XC_SIZE`` entries (unused ones stay zero); inside the simulator's fine-step
loop ``command`` and ``deriv`` receive it as a tuple so that it stays in registers.

**Cache rule.** numba caches a function that *calls* kernels it finds as globals, but not one
that receives them as arguments. So the shared loop (:func:`sourceseek.sim.loop.closed_loop`) is
inlined into one small wrapper per design that names the design's kernels as globals; those
wrappers live on the simulator's side, in :mod:`sourceseek.sim.runners`, so that a design module
(and the controller object a robot runs) imports no simulation code.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

from ._jit import inline_kernel
from .layout import Layout

# The held command lives at the front of every design's discrete state: a design's state
# layout starts after this one (``Layout(after=COMMAND)``). After it, what the safety layer
# reported at the last sample (see below).
COMMAND = Layout()
S_V = COMMAND.slot("v")
S_OMEGA = COMMAND.slot("omega")
S_GUARD = COMMAND.slot("guard")  # the layer's status (safety.barrier: 0 free, 1 changed, ...)
S_GAP = COMMAND.slot("guard_gap")  # the nearest return's distance beyond the keep distance, m
S_BEARING = COMMAND.slot("guard_bearing")  # its bearing from the heading, rad
# the reading's age when it reached the design, s: a transport's delay, from the reading's own
# stamp (the ROS node writes it before each sample; 0 in the simulator, whose delay is the
# sensor's own)
S_AGE = COMMAND.slot("reading_age")
XC_SIZE = 4  # continuous controller states (HPF, amplitude, ...), padded with zeros


# The latest scan (see above): its header, then one range per beam from ``SCAN_HEAD``.
SCAN = Layout()
SC_T = SCAN.slot("stamp")
SC_X = SCAN.slot("x")
SC_Y = SCAN.slot("y")
SC_TH = SCAN.slot("theta")
SC_MX = SCAN.slot("mount_x")
SC_MY = SCAN.slot("mount_y")
SC_ANGLE_MIN = SCAN.slot("angle_min")
SC_INC = SCAN.slot("angle_increment")
SC_N = SCAN.slot("beams")
SC_RMIN = SCAN.slot("range_min")
SC_RMAX = SCAN.slot("range_max")
SCAN_HEAD = SCAN.size

# A reading beyond this magnitude measures nothing (its square overflows): a dropout.
MAX_READING = 1e100


@inline_kernel
def accept_measurement(s, y, i_last, i_dropouts):
    """The dropout rule every design follows: a non-finite measurement, or one beyond
    ``MAX_READING``, is counted in ``s[i_dropouts]`` and replaced by the last valid one,
    ``s[i_last]`` (NaN before the first). Returns ``(valid, y to use)``.
    """
    if y != y or abs(y) > MAX_READING:
        s[i_dropouts] += 1.0
        return False, s[i_last]
    s[i_last] = y
    return True, y


# The spike gate (gate_spike): its block of a design's state, offsets from the block's start.
SPIKE = Layout()
SPK_SCALE = SPIKE.slot("spike_scale")  # the mean jump of recent readings
SPK_RUN = SPIKE.slot("spike_run")  # gated readings in a row at one level
SPK_COUNT = SPIKE.slot("spike_count")  # readings the scale has seen
SPK_SPIKES = SPIKE.slot("spikes")  # readings gated so far
SPK_LEVEL = SPIKE.slot("spike_level")  # the level the gated run is at
SPIKE_WARMUP = 10  # accepted readings that set the scale before the gate acts
SPIKE_MEMORY = 20.0  # readings the scale averages over
SPIKE_RUN = 3  # gated readings in a row at one new level are a real change: the next is taken


@inline_kernel
def gate_spike(s, y, gate, i_last, i_slots):
    """A reading that jumps from the last valid one, ``s[i_last]``, by more than ``gate`` times
    the mean jump of recent readings is a spike: counted in ``s[i_slots + SPK_SPIKES]`` and returned
    as NaN (a dropout for ``accept_measurement``). A spike of 1e30 would otherwise sit in a
    high-pass filter's state for many filter time constants, driving the robot at full
    speed. ``SPIKE_RUN`` gated readings in a row that agree with each other are a real change
    of level (a light switched on, a source that moved): the next one at that level is taken;
    garbage that does not agree with itself never is. ``gate <= 0``: no gate.
    """
    if gate <= 0.0 or y != y or abs(y) > MAX_READING:
        return y
    last = s[i_last]
    if last != last:  # the first valid reading
        return y
    jump = abs(y - last)
    scale, run, count = s[i_slots + SPK_SCALE], s[i_slots + SPK_RUN], s[i_slots + SPK_COUNT]
    if count >= SPIKE_WARMUP and jump > gate * scale:
        if run > 0.0 and abs(y - s[i_slots + SPK_LEVEL]) <= gate * scale:
            run += 1.0  # at the level the gated readings before it were
        else:
            run = 1.0
            s[i_slots + SPK_LEVEL] = y
        if run <= SPIKE_RUN:
            s[i_slots + SPK_RUN] = run
            s[i_slots + SPK_SPIKES] += 1.0
            return math.nan
    s[i_slots + SPK_RUN] = 0.0
    if jump > 0.0:  # a robot standing still with an ideal sensor must not shrink the scale
        count += 1.0
        s[i_slots + SPK_COUNT] = count
        s[i_slots + SPK_SCALE] = scale + (jump - scale) / min(count, SPIKE_MEMORY)
    return y


class ControllerKernels(NamedTuple):
    """The compiled functions of one design, and the sizes of its state arrays."""

    init: Any
    sample: Any
    command: Any
    deriv: Any
    log: Any
    n_state: int
    n_cont: int
    n_log: int
