"""``robust``: our design that seeks from wherever the robot is put down, and stops on evidence.

Why the paper's design cannot: its amplitude decays at the adaptation rate wherever the gradient
is weak, so its stop is in effect a timer (``a0 exp(-lambda t) < eps``), and its speed scales
with the reading. This design keeps the paper's idea, estimate the gradient from the reading
along the robot's own motion, and changes what the estimate is used for:

* **Estimator**: a local quadratic model of the reading about the sensor, ``f + g.d + d^T H d/2``,
  fitted by forgetting least squares over the dead-reckoned path
  (:mod:`sourceseek.designs.estimators.local_quadratic`). Its residual variance is the noise
  level, so every decision below is a statistic (a t-value, a confidence radius) that does not
  change when the reading is scaled or offset. Three such fits run side by side, over
  ``memory_length`` of path, over a quarter of it (the local fit) and over an eighth (the
  nearest); the long one is used unless its residual is well above the sensor's noise (measured
  apart from any model), and then the shorter one that misfits least (the nearest only while
  climbing or at a peak). Far from the source the long memory averages the noise out of a weak
  gradient; near a peak narrower than the memory (a light hung low) a quadratic fits only
  locally, and a shorter fit finds the peak without first forgetting the flanks it climbed.
  Circling a peak the long fit forgets by time alone; once a shorter fit explains the readings
  there and the long one does not, the long one restarts from it and gathers every orbit from
  then on. With a slow sensor the nearest takes each reading with the response undone (what
  the sensor took in since the last reading): a reading averages three time constants of path,
  wider than a low light's crown, which no quadratic fits.
* **Steering**: the estimate steers speed and heading. Without a significant gradient
  (``t < confidence``) the robot explores on loops of radius ``explore_radius``; with one it
  drives along it at a speed that grows with the t-value, weaving ``+-weave_amplitude`` about
  the direction so that the cross-gradient stays observable; once the curvature is confidently
  negative (both eigenvalues of ``H`` below zero by two standard deviations) and the Newton step
  ``-H^-1 g`` is within reach, it drives to the estimated peak, slowing as it nears it. Where
  no fit explains the readings and none shows a gradient (past a crown narrower than the
  readings' spacing), exploring would loop away from the peak; after a climb it goes back
  instead, at half cruise, to where the best smoothed reading was taken.
* **Stop on evidence**: circling the estimated peak on ``orbit_radius``, it stops when the
  peak lies within ``stop_radius`` of the sensor with 95 % confidence (``|H^-1 g| + 2 sigma <
  stop_radius``), the fitted level is not below the best seen (the reading no longer
  improves) and the fit explains the readings to within twice the noise, for
  ``confirm_samples`` samples in a row, and with a slow sensor for as long as
  it takes to answer (three rise times and its delay: a reading that contradicts the stop is
  still on its way). Far from the source, in a weak gradient, the curvature is not negative
  (the tail of a light or a plume is convex), so it keeps seeking however long that takes;
  nothing counts elapsed time.
* **Re-arm**: stopped, it watches the smoothed reading; when it leaves its level at the stop by
  more than ``rearm_sigmas`` of its own standard error (the source moved, a light changed), the
  fit is forgotten and seeking resumes. The level is the fit's while the sensor and the
  smoothing settle (with its misfit, the residual beyond the noise, in its error), and then the
  settled reading's own (the fit's can be off by more than its standard error, and a stop at the
  source would re-arm on that).
* **Defaults from the robot**: the speed and turn-rate limits, the wheel separation, the
  driver's quantisation and the sensor's mount come from the robot (a scenario or the ROS
  node fills them in when left out); every command is clamped to them by the same driver
  model the simulator uses, so the dead reckoning integrates what the wheels will do. On an
  ideal unicycle ``max_speed`` alone sets the scale.
"""

from __future__ import annotations

import math
from typing import Any, Literal

import numpy as np
from pydantic import Field, field_validator

from .._jit import kernel
from ..errors import ParameterError
from ..kernels import COMMAND, S_AGE, S_BEARING, S_GAP, S_GUARD
from ..layout import Layout
from ..world.robots import drive_command
from ..world.sensors import MAX_TIME_CONSTANT
from .base import (
    S_OMEGA,
    S_V,
    Controller,
    ControllerKernels,
    ParamsModel,
    accept_measurement,
    tune_range,
)
from .estimators.local_quadratic import (
    LQ_COV,
    LQ_N,
    LQ_SIZE,
    LQ_THETA,
    LQ_WORK,
    N_LQ,
    TH_F,
    TH_GX,
    TH_GY,
    TH_HXX,
    TH_HXY,
    TH_HYY,
    lq_add_at,
    lq_copy,
    lq_move,
    lq_predict,
    lq_reset,
    residual_variance,
    solve,
)
from .estimators.sensor_path import (
    PATH_SIZE,
    RE_PHI,
    RESPONSE_SIZE,
    RING,
    UN_PSI,
    UNDO_SIZE,
    path_at,
    path_push,
    response_reset,
    response_step,
    undo_reading,
    undo_reset,
    undo_step,
)
from .gekf_design import STOP_MODES, STOP_NEVER, STOP_REARM

# the minimum turning radius a robot without a turn-rate limit is given (m)
TURN_RADIUS = 0.08
MAX_DELAY = 20.0  # s, the longest sensor delay a setting may give


class RobustParams(ParamsModel):
    """Parameters of ``robust``. Only ``sample_time`` and the robot's limits matter to a user;
    every other default serves every benchmark suite. The behaviour's gains (cruise fraction to
    re-arm sigmas) were found by ``sourceseek tune rooms -c robust`` (150 trials x 40 runs of
    each family) and checked on what the tuner never saw: the plumes and quadratic suites,
    ``tb3-light``, ``tb3-light-anywhere`` and ``paper-sim-noisy``.
    """

    sample_time: float = Field(
        0.1,
        ge=1e-4,
        le=1.0,
        description="[dt] controller sample time, s",
        json_schema_extra={"symbol": "dt"},
    )
    # -- the robot (filled in from the scenario's robot or the ROS node's preset) -------------
    max_speed: float | None = Field(
        None,
        gt=0,
        le=10.0,
        description="largest forward speed, m/s (default: the robot's, else 0.22)",
    )
    max_turn_rate: float | None = Field(
        None,
        gt=0,
        le=50.0,
        description="largest turn rate, rad/s (default: the robot's, else max_speed / 0.08 m)",
    )
    wheel_separation: float | None = Field(
        None,
        ge=0,
        le=5.0,
        description="m; each wheel is "
        "held to max_speed (default: the robot's, else 0: "
        "no wheel limit)",
    )
    command_quantisation: float | None = Field(
        None,
        ge=0,
        le=0.1,
        description="the driver "
        "truncates commands to multiples of this "
        "(default: the robot's, else 0)",
    )
    sensor_offset: float | None = Field(
        None,
        ge=-1.0,
        le=1.0,
        description="sensor ahead of the axle, m (default: the robot's, else 0)",
    )
    # -- the sensor (filled in from the scenario's sensor or the ROS node's parameters) --------
    sensor_delay: float | Literal["estimate"] | None = Field(
        None,
        description="how late a reading arrives, s: each is fitted where the sensor was then "
        "(default: the scenario's sensor's, or the ROS node's measurement.delay; else, or "
        '"estimate": found from the readings, within max_sensor_delay)',
        json_schema_extra={"allowed": f'a number of seconds in [0, {MAX_DELAY:g}], or "estimate"'},
    )
    sensor_rise_time: float | None = Field(
        None,
        ge=0,
        le=MAX_TIME_CONSTANT,
        description="the sensor's first-order response while the reading rises, s (default: the "
        "scenario's sensor's, else 0: at once)",
    )
    sensor_decay_time: float | None = Field(
        None,
        ge=0,
        le=MAX_TIME_CONSTANT,
        description="the same while it falls, s (default: the scenario's sensor's, else the "
        "rise time)",
    )
    max_sensor_delay: float = Field(
        2.0,
        gt=0,
        le=MAX_DELAY,
        description="the longest delay an estimate considers, s",
    )
    # -- the design ---------------------------------------------------------------------------
    cruise_fraction: float = Field(
        0.978,
        gt=0,
        le=1,
        description="cruise speed / max_speed",
        json_schema_extra={"tune": tune_range(0.3, 1.0)},
    )
    explore_radius: float = Field(
        0.107,
        gt=0,
        le=2.0,
        description="radius of the exploration loops while no gradient is significant, m",
        json_schema_extra={"tune": tune_range(0.05, 0.5, log=True)},
    )
    memory_time: float = Field(
        24.8,
        gt=0,
        le=1e4,
        description="[tau] readings fade with age, s",
        json_schema_extra={"tune": tune_range(5.0, 60.0, log=True)},
    )
    memory_length: float = Field(
        1.0,
        gt=0,
        le=100.0,
        description="[ell] readings fade with the distance travelled since, m "
        "(in the local and the nearest fit, four and eight times as fast)",
    )
    confidence: float = Field(
        1.58,
        gt=0,
        le=20,
        description="gradient t-value above which the robot follows the gradient",
        json_schema_extra={"tune": tune_range(1.5, 4.0)},
    )
    weave_amplitude: float = Field(
        0.429,
        ge=0,
        le=1.5,
        description="[beta] heading weave about the gradient direction, rad",
        json_schema_extra={"tune": tune_range(0.2, 1.2)},
    )
    weave_frequency: float | None = Field(
        None,
        gt=0,
        le=100.0,
        description="heading weave, rad/s (default min(1, pi / (4 dt)): far under Nyquist)",
    )
    heading_gain: float = Field(
        1.42,
        gt=0,
        le=20,
        description="heading error -> turn rate, 1/s",
        json_schema_extra={"tune": tune_range(0.5, 4.0, log=True)},
    )
    approach_time: float = Field(
        1.09,
        gt=0,
        le=100,
        description="speed near the peak = Newton distance / approach_time, s",
        json_schema_extra={"tune": tune_range(0.5, 5.0, log=True)},
    )
    trust_radius: float = Field(
        0.117,
        gt=0,
        le=10,
        description="Newton steps longer than this are not trusted (gradient steering instead), m",
        json_schema_extra={"tune": tune_range(0.1, 1.5, log=True)},
    )
    stop_radius: float = Field(
        0.04,
        gt=0,
        le=1.0,
        description="the 95 % confidence radius of "
        "the estimated peak that ends the search (the robot then moves "
        "onto the estimate and stops), m",
    )
    orbit_radius: float = Field(
        0.08,
        gt=0,
        le=1.0,
        description="the radius the sensor circles the estimated peak on while it locates it "
        "(readings all round the peak pin it down), m",
    )
    confirm_samples: int = Field(
        5, ge=1, le=1000, description="samples in a row the stop evidence must hold"
    )
    rearm_sigmas: float = Field(
        4.83,
        gt=0,
        le=100,
        description="departure of the smoothed "
        "reading from its level at the stop that restarts seeking, in "
        "its standard errors",
        json_schema_extra={"tune": tune_range(3.0, 12.0)},
    )
    outlier_sigmas: float = Field(
        6.0,
        gt=1,
        le=1000,
        description="a reading this many "
        "standard deviations off the fit is skipped (a second in a row "
        "is taken: the field changed, or the fit no longer holds)",
    )
    follow_gap: float = Field(
        0.05,
        gt=0,
        le=1.0,
        description="blocked on the way up, the boundary is followed this far beyond what the "
        "safety layer keeps, m",
    )
    follow_patience: float = Field(
        40.0,
        gt=0,
        le=1e4,
        description="following a boundary with no better reading for this long changes the side "
        "(twice: gives up following for as long), s",
    )
    stop_mode: Literal["rearm", "latch", "never"] = Field(
        "rearm",
        description="stop on evidence and re-arm when the reading changes, stay "
        "stopped, or never stop",
    )

    @field_validator("sensor_delay", mode="before")
    @classmethod
    def _delay(cls, v: Any) -> Any:
        if v is None or v == "estimate":
            return v
        if isinstance(v, bool) or not isinstance(v, int | float) or not 0 <= v <= MAX_DELAY:
            raise ValueError("sensor_delay")
        return float(v)

    def resolved(self) -> dict[str, float]:
        """The robot- and sensor-dependent values with their fallbacks applied."""
        v = self.max_speed if self.max_speed is not None else 0.22
        rise = self.sensor_rise_time or 0.0
        estimate = not isinstance(self.sensor_delay, float | int)
        return {
            "sensor_delay": 0.0 if estimate else float(self.sensor_delay),  # type: ignore[arg-type]
            "estimate_delay": 1.0 if estimate else 0.0,
            "sensor_rise_time": rise,
            "sensor_decay_time": self.sensor_decay_time
            if self.sensor_decay_time is not None
            else rise,
            "max_speed": v,
            "max_turn_rate": self.max_turn_rate
            if self.max_turn_rate is not None
            else v / TURN_RADIUS,
            "wheel_separation": self.wheel_separation or 0.0,
            "command_quantisation": self.command_quantisation or 0.0,
            "sensor_offset": self.sensor_offset or 0.0,
            # (within the sample clock's Nyquist rate and the sensor's response: a weave the
            # response smooths away tells the fit nothing)
            "weave_frequency": self.weave_frequency
            if self.weave_frequency is not None
            else min(1.0, math.pi / (4.0 * self.sample_time), 1.0 / max(rise, 1e-300)),
        }


PARAMS = Layout()
P_DT = PARAMS.slot("dt")
P_VMAX = PARAMS.slot("max_speed")
P_WMAX = PARAMS.slot("max_turn_rate")
P_SEP = PARAMS.slot("wheel_separation")
P_QUANT = PARAMS.slot("command_quantisation")
P_OFFSET = PARAMS.slot("sensor_offset")
P_CRUISE = PARAMS.slot("cruise_fraction")
P_REXP = PARAMS.slot("explore_radius")
P_TAU = PARAMS.slot("memory_time")
P_ELL = PARAMS.slot("memory_length")
P_CONF = PARAMS.slot("confidence")
P_BETA = PARAMS.slot("weave_amplitude")
P_WWEAVE = PARAMS.slot("weave_frequency")
P_KH = PARAMS.slot("heading_gain")
P_TAPP = PARAMS.slot("approach_time")
P_TRUST = PARAMS.slot("trust_radius")
P_RSTOP = PARAMS.slot("stop_radius")
P_ORBIT = PARAMS.slot("orbit_radius")
P_CONFIRM = PARAMS.slot("confirm_samples")
P_REARM = PARAMS.slot("rearm_sigmas")
P_OUTLIER = PARAMS.slot("outlier_sigmas")
P_STOPMODE = PARAMS.slot("stop_mode")
P_FGAP = PARAMS.slot("follow_gap")
P_PATIENCE = PARAMS.slot("follow_patience")
P_DELAY = PARAMS.slot("sensor_delay")  # given (or the estimate's start)
P_ESTIMATE = PARAMS.slot("estimate_delay")  # 1: estimated from the readings
P_RISE = PARAMS.slot("sensor_rise_time")
P_DECAY = PARAMS.slot("sensor_decay_time")
P_DMAX = PARAMS.slot("max_sensor_delay")
N_PARAMS = PARAMS.size

MODE_EXPLORE, MODE_GRADIENT, MODE_NEWTON, MODE_STOPPED, MODE_FINAL = 0.0, 1.0, 2.0, 3.0, 4.0
MODE_FOLLOW = 5.0
MODE_RETURN = 6.0
MODE_NAMES = {  # the mode signal's values
    MODE_EXPLORE: "explore",
    MODE_GRADIENT: "gradient",
    MODE_NEWTON: "newton",
    MODE_STOPPED: "stopped",
    MODE_FINAL: "final move",
    MODE_FOLLOW: "boundary",
    MODE_RETURN: "return",
}
# Around obstacles (the safety layer's report, kernels.S_GUARD ...)
BLOCK_SAMPLES = 3  # samples in a row the layer held the robot to under half its asked speed
FOLLOW_SPEED = 0.6  # boundary following at this fraction of cruise
GAP_GAIN = 10.0  # rad per m of the gap's error: the heading's pull towards the boundary
FREE_GAP = 0.3  # m: a boundary this far away blocks nothing
LEAVE_ANGLE = 0.5 * math.pi  # the way up is free when it points this far from the boundary
CORNER_RADIUS = 0.2  # m: the boundary lost (a corner), the robot turns round it on this radius
MAX_FLIPS = 2  # changes of side before it gives up following for a while
SHADOW_RUN = 12.0  # readings in a row far below the fit kept out of it (a shadow)
EDGE_RUN = 5.0  # readings in a row far below the fit: a shadow's edge blocks the way up
FLAT_SIGMAS = 4.0  # readings in shade differ by at most this many noise std (of a difference)
EDGE_RADIUS = 0.3  # m: the edge follower's turns, towards the dark side or away from it
FINAL_TOLERANCE = 0.005  # m: the last move ends this close to the estimated peak
WEAVE_COST = 0.2  # the largest share of forward speed the weave may cost a wheeled robot
EXPLORE_SPEED = 0.66  # explore loops at this fraction of cruise (x 1.5 at their fastest)
CIRCLING_MEMORY = 10.0  # memory_time is this many times longer while circling a peak
SMOOTHING_TIME = 1.0  # s, the time constant of the smoothed reading watched while stopped
SETTLE_RISES = 3.0  # a first-order response is within 5 % of its input after 3 time constants
FINAL_ALIGN = 0.05  # rad: it turns on the spot until the peak is this close to ahead
STATE = Layout(after=COMMAND)
S_DROPOUTS = STATE.slot("dropouts")
S_YLAST = STATE.slot("y_last")
S_READY = STATE.slot("ready")
S_YREF = STATE.slot("y_ref")
S_YMIN = STATE.slot("y_min")
S_YMAX = STATE.slot("y_max")
S_PX = STATE.slot("pos_x")
S_PY = STATE.slot("pos_y")
S_HEADING = STATE.slot("heading")
S_PREV_T = STATE.slot("prev_t")
S_HAVE_PREV = STATE.slot("have_prev")
S_MODE = STATE.slot("mode")
S_STOPPED = STATE.slot("stopped")
S_STOP_TIME = STATE.slot("stop_time")
S_SIGMA = STATE.slot("sigma")
S_TVAL = STATE.slot("t_value")
S_NDIST = STATE.slot("newton_distance")
S_NSIG = STATE.slot("newton_sigma")
S_HMAX = STATE.slot("hess_max")
S_LEVEL = STATE.slot("level")
S_BEST = STATE.slot("best_level")
S_BEST_X = STATE.slot("best_x")  # where the best smoothed reading was taken (dead-reckoned)
S_BEST_Y = STATE.slot("best_y")
S_BEST_T = STATE.slot("best_time")  # when it was noted
S_YSTOP = STATE.slot("stop_level")
S_EMA = STATE.slot("ema")
S_STOP_SIGMA = STATE.slot("stop_sigma")
S_REARMS = STATE.slot("rearms")
S_OUTLIERS = STATE.slot("outliers")
S_ORUN = STATE.slot("outlier_run")
S_CONFIRM = STATE.slot("confirm")
S_GX = STATE.slot("grad_x")
S_GY = STATE.slot("grad_y")
S_EPHASE = STATE.slot("explore_phase")
S_Y1 = STATE.slot("y_prev")
S_Y2 = STATE.slot("y_prev2")
S_Y3 = STATE.slot("y_prev3")
S_D3 = STATE.slot("d3_mean")
S_ND3 = STATE.slot("d3_count")
S_NOISE = STATE.slot("noise")
S_YSTOP_SD = STATE.slot("stop_level_sd")
S_FIT = STATE.slot("fit_ok")
S_TX = STATE.slot("target_x")
S_TY = STATE.slot("target_y")
S_TDIST = STATE.slot("target_distance")
S_NPATH = STATE.slot("newton_path")
S_HT = STATE.slot("curvature_t")
S_ACTIVE = STATE.slot("active_fit")
S_ASK_V = STATE.slot("asked_v")  # the speed it asked for (the layer may have given less)
S_BLOCKED = STATE.slot("blocked")  # samples in a row held back
S_SIDE = STATE.slot("follow_side")  # +1: the boundary on the right, -1: on the left
S_YBLOCK = STATE.slot("block_level")  # the smoothed reading where it was blocked
S_FBEST = STATE.slot("follow_best")
S_FBEST_T = STATE.slot("follow_best_t")
S_FLIPS = STATE.slot("follow_flips")
S_SUPPRESS = STATE.slot("follow_suppressed_until")
S_FOLLOWS = STATE.slot("follows")
S_EDGE = STATE.slot("following_edge")  # 1: the boundary is a shadow's edge, not an obstacle
S_YEDGE = STATE.slot("edge_level")  # readings below it are on the edge's dark side
S_LOWRUN = STATE.slot("low_run")  # readings far below the fit in a row, level (a shadow)
S_YDARK = STATE.slot("dark_level")  # the first of them
S_DELAY = STATE.slot("sensor_delay")  # the delay in use (given or estimated), s
S_PERIOD = STATE.slot("reading_period")  # the time between readings, smoothed, s
S_TREAD = STATE.slot("read_time")  # when the last valid reading came
S_EST_AGE = STATE.slot("estimate_age")  # samples since the delay was last estimated
S_EPRED = STATE.slot("ema_predicted")  # stopped: the smoothed reading the fit at the stop expects
S_ANCHORED = STATE.slot("anchored")  # stopped: 1 once the watched level is the settled reading
S_STOP_MISFIT = STATE.slot("stop_misfit")  # the fit's residual beyond the noise, at the stop
S_THSTOP = STATE.block("stop_fit", N_LQ)  # the fit's solution at the stop
S_PATH = STATE.block("path", PATH_SIZE)  # the sensor's recent path
S_RESP = STATE.block("response", RESPONSE_SIZE)  # a reading's regressor under the delay in use
# the delay estimate's hypotheses: each a fit over memory_length and a regressor
N_CAND = 9
CAND = Layout()
CA_FIT = CAND.block("fit", LQ_SIZE)
CA_RESP = CAND.block("response", RESPONSE_SIZE)
CAND_SIZE = CAND.size
S_CANDS = STATE.block("candidates", N_CAND * CAND_SIZE)
S_CAND_VAR = STATE.block("candidate_variance", N_CAND)  # their smoothed residual variances
S_CAND_RAW = STATE.block("candidate_raw_variance", N_CAND)  # this scoring's, unsmoothed
S_NSCORE = STATE.slot("candidate_scores")  # how many times they were scored
S_LQ = STATE.block("fit", LQ_SIZE)  # the fit over memory_length
S_LQ_LOCAL = STATE.block("local_fit", LQ_SIZE)  # the same fit over a shorter memory
S_LQ_NEAR = STATE.block("near_fit", LQ_SIZE)  # and over a shorter one still
S_UNDO = STATE.block("undo", UNDO_SIZE)  # the readings with the response undone, for the nearest
FITS = (S_LQ, S_LQ_LOCAL, S_LQ_NEAR)  # every fit, longest first
S_WORK = STATE.block("work", LQ_WORK)
N_STATE = STATE.size
LOG = Layout()
L_MEASUREMENT = LOG.slot("measurement")
L_LEVEL = LOG.slot("level")
L_SIGMA = LOG.slot("sigma")
L_TVAL = LOG.slot("t_value")
L_GX = LOG.slot("grad_x")
L_GY = LOG.slot("grad_y")
L_HMAX = LOG.slot("hess_max")
L_NDIST = LOG.slot("newton_distance")
L_NSIG = LOG.slot("newton_sigma")
L_MODE = LOG.slot("mode")
L_STOPPED = LOG.slot("stopped")
L_STOP_TIME = LOG.slot("stop_time")
L_DROPOUTS = LOG.slot("dropouts")
L_OUTLIERS = LOG.slot("outliers")
L_REARMS = LOG.slot("rearms")
L_PX = LOG.slot("pos_x")
L_PY = LOG.slot("pos_y")
L_BEST = LOG.slot("best_level")
L_NOISE = LOG.slot("noise")
L_HT = LOG.slot("curvature_t")
L_LOCAL = LOG.slot("local_fit")
L_FOLLOWS = LOG.slot("follows")
L_GAP = LOG.slot("obstacle_gap")
L_DELAY = LOG.slot("sensor_delay")
L_EDGE = LOG.slot("shadow_edge")
SIGNALS = LOG.names
# a reading this large cannot be a measurement of anything (and its square would overflow)
HUGE = 1e100
# the fit's prior, relative to the data in each direction: "no gradient, no curvature" (enough
# to resolve directions the path leaves unexcited, too little to bias the others)
PRIOR_LOADING = 1e-6
# on a noise-free field, changes below this fraction of the readings' range seen while seeking
# are rounding: stopped, not a moved source; a fit's residual, no misfit
RESOLUTION = 1e-4
NOISE_TIME = 20.0  # s, the window of the model-free noise estimate
NOISE_CLIP = 4.0  # a difference this many times the mean is clipped to it
NOISE_SETTLE = 10.0  # differences in the mean before any is clipped
MISFIT_RATIO = 2.0  # fit residual / sensor noise above which a fit misfits
LOCAL_MEMORY = 0.25  # the local fit's memory length, as a fraction of memory_length
NEAR_MEMORY = 0.125  # the nearest fit's
RETURN_SPEED = 0.5  # the speed back to the best reading's place, as a fraction of cruise
# how far the best smoothed reading must stand above the first, in noise sd, for its place to
# be worth going back to (after a climb; on a flat floor the best is the noise's)
RETURN_CLIMB = 10.0
# readings after the best was noted for which its place stays worth going back to (then the
# robot has been back and found nothing better: a shadow's edge, not a crown)
RETURN_READINGS = 40.0
ESTIMATE_EVERY = 5  # samples between two estimates of the sensor's delay
ESTIMATE_TIME = 20.0  # s, the smoothing of the hypotheses' scores
SWITCH_EVIDENCE = 30.0  # the residual sum of squares a better delay must save, in variances
PERIOD_GAIN = 0.1  # the reading period's smoothing, per reading
MEMORY_READINGS = 40.0  # the fewest readings the fit's memory holds at cruise speed
# the local fit's fewest readings at cruise speed, and the count at which it is used: one more
# than the quadratic's parameters, so that its residual still measures misfit
LOCAL_READINGS = N_LQ + 1.0
FIT_READINGS = 2.0  # readings per parameter the long fit needs before it is used


def path_span(sample_time: float) -> float:
    """The longest delay the design's kept path covers, s."""
    return (RING - 2) * sample_time


@kernel
def _wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@kernel
def _init(p, s, xc, t0, heading0):
    s[:] = 0.0
    s[S_YLAST] = np.nan
    s[S_STOP_TIME] = np.nan
    s[S_SIGMA] = np.nan
    s[S_NDIST] = np.nan
    s[S_NSIG] = np.nan
    s[S_HMAX] = np.nan
    s[S_LEVEL] = np.nan
    s[S_BEST] = -np.inf
    s[S_EMA] = np.nan
    undo_reset(s, S_UNDO)
    s[S_Y1] = np.nan
    s[S_Y2] = np.nan
    s[S_Y3] = np.nan
    s[S_NOISE] = np.nan
    s[S_HEADING] = heading0
    s[S_PREV_T] = t0
    s[S_ACTIVE] = S_LQ
    s[S_GAP], s[S_BEARING] = np.inf, np.nan  # nothing near, until a safety layer says
    s[S_DELAY] = p[P_DELAY]
    s[S_PERIOD] = p[P_DT]
    xc[:] = 0.0


@kernel
def _dead_reckon(p, s, t, heading):
    """The sensor's displacement over the interval just ended, from the held command and the
    headings at both ends (the chord of a constant-curvature arc).
    """
    th0 = s[S_HEADING]
    dth = heading - th0
    half = 0.5 * dth
    sinc = math.sin(half) / half if abs(half) > 1e-9 else 1.0
    chord = s[S_V] * (t - s[S_PREV_T]) * sinc
    mid = th0 + half
    off = p[P_OFFSET]
    dx = chord * math.cos(mid) + off * (math.cos(heading) - math.cos(th0))
    dy = chord * math.sin(mid) + off * (math.sin(heading) - math.sin(th0))
    return dx, dy


@kernel
def _take_reading(p, s, yr):
    """Add a reading (relative to the first) unless it is an outlier against the fit.

    One is skipped, a second in a row is taken (one reading far off is a spike; two are the
    field, or a fit that no longer holds, as past a peak crossed between readings). A run of
    readings far below the fit and level with one another (within ``FLAT_SIGMAS``) is a
    shadow's edge (a step down to the ambient light, which no quadratic explains): it is
    counted (``S_LOWRUN``, the lit and dark levels kept for the edge follower) and kept out of
    the fit for ``SHADOW_RUN`` readings, so that the fit of the lit floor survives it (and no
    longer: a fit of the lit side alone would put a peak at the shadow's edge); following a
    shadow's edge, the dark readings stay out.
    Readings that keep falling are no shadow but a peak passed faster than the fit foresaw (a
    sensor read seldom near a sharp light): each starts the count afresh, and after two they are
    taken.
    """
    if s[S_MODE] == MODE_FOLLOW and s[S_EDGE] > 0.0 and yr + s[S_YREF] < s[S_YEDGE]:
        return
    sig = max(s[S_SIGMA], s[S_NOISE])
    o = int(s[S_ACTIVE])
    phi = s[S_RESP + RE_PHI : S_RESP + RE_PHI + N_LQ]
    if s[S_FIT] > 0.0 and sig == sig:
        pred, pv = lq_predict(s, o, phi)
        sd = sig * math.sqrt(1.0 + max(pv, 0.0))
        # a shadow: low readings level with one another (the floor in shade reads the ambient
        # light; past a sharp peak the readings keep falling, and each starts the count afresh)
        low = yr < pred
        level = abs(yr + s[S_YREF] - s[S_YDARK]) <= FLAT_SIGMAS * math.sqrt(2.0) * s[S_NOISE]
        run = min(SHADOW_RUN, 1.0 + s[S_LOWRUN]) if low else 1.0
        if abs(yr - pred) > p[P_OUTLIER] * sd and s[S_ORUN] < run:
            if low:
                if s[S_LOWRUN] == 0.0 or not level:
                    # between lit (the smoothed reading: not the fit, whose extrapolation
                    # past a peak would put the whole floor on the dark side) and dark
                    s[S_YEDGE] = 0.5 * (s[S_EMA] + yr + s[S_YREF])
                    s[S_YDARK] = yr + s[S_YREF]
                    s[S_LOWRUN] = 0.0
                s[S_LOWRUN] += 1.0
            s[S_ORUN] += 1.0
            s[S_OUTLIERS] += 1.0
            return
    s[S_ORUN] = 0.0
    s[S_LOWRUN] = 0.0
    lq_add_at(s, S_LQ, yr, phi)
    lq_add_at(s, S_LQ_LOCAL, yr, phi)
    # the nearest takes it with the response undone: near a light hung low a reading's
    # footprint (three time constants of path) is wider than the crown, which no quadratic
    # then fits; what the sensor took in since the last reading is the field along that
    # stretch alone. (Only the nearest: undoing a slow response amplifies the noise, which
    # the longer fits, there for a weak gradient, cannot afford)
    u = undo_reading(s, S_UNDO, yr, phi)
    lq_add_at(s, S_LQ_NEAR, u, s[S_UNDO + UN_PSI : S_UNDO + UN_PSI + N_LQ])
    if p[P_ESTIMATE] > 0.0:
        for k in range(N_CAND):
            c = S_CANDS + k * CAND_SIZE
            lq_add_at(s, c + CA_FIT, yr, s[c + CA_RESP + RE_PHI : c + CA_RESP + RE_PHI + N_LQ])
    s[S_YMIN] = min(s[S_YMIN], yr)
    s[S_YMAX] = max(s[S_YMAX], yr)


@kernel
def _track_noise(p, s, y):
    """The sensor's noise, model-free, from the readings' third differences.

    The mean of ``|y_k - 3 y_(k-1) + 3 y_(k-2) - y_(k-3)|`` over about NOISE_TIME s, which for
    white noise of std sigma is ``sigma sqrt(20) sqrt(2 / pi)``. (A third difference cancels
    the field's own curvature along the path, which a second one would count as noise where
    readings are far apart: a slow sensor near a narrow peak.)
    """
    y1, y2, y3 = s[S_Y1], s[S_Y2], s[S_Y3]
    if y1 == y1 and y2 == y2 and y3 == y3:
        d3 = abs(y - 3.0 * y1 + 3.0 * y2 - y3)
        if s[S_ND3] >= NOISE_SETTLE:  # a step (a shadow's edge) is no noise: clipped (noise:
            # 0.1 %) once the mean is one of many (one difference may be 0 by chance)
            d3 = min(d3, NOISE_CLIP * s[S_D3])
        # (a plain mean until NOISE_TIME is filled, so that the first difference does not set
        # the level for a minute)
        s[S_ND3] += 1.0
        gain = max(1.0 / s[S_ND3], min(1.0, s[S_PERIOD] / NOISE_TIME))
        s[S_D3] += gain * (d3 - s[S_D3])
        s[S_NOISE] = s[S_D3] * math.sqrt(0.5 * math.pi / 20.0)
    s[S_Y3], s[S_Y2], s[S_Y1] = y2, y1, y


@kernel
def _shorter_fit(s, o, var, short, fits, work):
    """The fit ``short`` and its residual variance, if it holds its LOCAL_READINGS and misfits
    less than ``o`` (of ``var``); else ``o`` and ``var``.
    """
    if not (s[short + LQ_N] >= LOCAL_READINGS and solve(s, short, PRIOR_LOADING, work)):
        return o, var
    v = residual_variance(s, short)
    if not (v == v and not v >= var):
        return o, var
    # circling a peak, the long fit no longer forgets by distance, so the readings of the way
    # up (which a quadratic of the peak does not fit) would stay in it for minutes: where the
    # shorter fit explains the peak and the long one does not, the long one restarts from it,
    # and gathers every orbit from there
    if s[S_MODE] == MODE_NEWTON and v <= fits:
        lq_copy(s, short, S_LQ)
    return short, v


@kernel
def _evidence(p, s):
    """Fit the model; set sigma, the gradient's t-value, the largest curvature and the Newton
    step. Returns ``(usable, gx, gy, newton_ok, nx, ny)``.
    """
    work = s[S_WORK : S_WORK + LQ_WORK]
    s[S_FIT] = 0.0
    # the long fit, unless it misfits (residual well above the sensor's noise) where a
    # shorter one misfits less: near a peak narrower than the memory, a quadratic fits only
    # locally. The nearest only while climbing or at a peak: exploring, the field is flat or
    # in shade, and so short a fit explains a shadow's edge as a peak.
    o = S_LQ
    ok = s[o + LQ_N] >= FIT_READINGS * N_LQ and solve(s, o, PRIOR_LOADING, work)
    var = residual_variance(s, o) if ok else math.nan
    fits = (MISFIT_RATIO * s[S_NOISE]) ** 2
    if not var <= fits:
        o, var = _shorter_fit(s, o, var, S_LQ_LOCAL, fits, work)
    if not var <= fits and (s[S_MODE] == MODE_GRADIENT or s[S_MODE] == MODE_NEWTON):
        o, var = _shorter_fit(s, o, var, S_LQ_NEAR, fits, work)
    ok = ok or o != S_LQ
    s[S_ACTIVE] = o
    if not ok:
        return False, 0.0, 0.0, False, 0.0, 0.0
    floor = 1e-9 * max(s[S_YMAX] - s[S_YMIN], 1e-300)  # a noise-free field
    if not var == var:
        return False, 0.0, 0.0, False, 0.0, 0.0
    s[S_FIT] = 1.0
    var = max(var, floor * floor)
    sig = math.sqrt(var)
    s[S_SIGMA] = sig
    th = s[o + LQ_THETA : o + LQ_THETA + N_LQ]
    cov = s[o + LQ_COV : o + LQ_COV + N_LQ * N_LQ].reshape((N_LQ, N_LQ))
    s[S_LEVEL] = th[TH_F] + s[S_YREF]
    gx, gy = th[TH_GX], th[TH_GY]
    s[S_GX], s[S_GY] = gx, gy
    # gradient t-value: sqrt(g^T Sigma_g^-1 g)
    a, b, c = var * cov[1, 1], var * cov[1, 2], var * cov[2, 2]
    det = a * c - b * b
    t2 = (c * gx * gx - 2.0 * b * gx * gy + a * gy * gy) / det if det > 0.0 else 0.0
    s[S_TVAL] = math.sqrt(max(t2, 0.0))
    # the largest curvature and its standard deviation (along its eigenvector)
    hxx, hxy, hyy = th[TH_HXX], th[TH_HXY], th[TH_HYY]
    m = 0.5 * (hxx + hyy)
    r = math.sqrt(0.25 * (hxx - hyy) ** 2 + hxy * hxy)
    lmax = m + r
    ux, uy = (hxy, lmax - hxx) if abs(hxy) > 1e-300 else ((1.0, 0.0) if hxx >= hyy else (0.0, 1.0))
    nu = math.hypot(ux, uy)
    ux, uy = ux / nu, uy / nu
    j0, j1, j2 = ux * ux, 2.0 * ux * uy, uy * uy
    vl = var * (
        j0 * (j0 * cov[3, 3] + j1 * cov[3, 4] + j2 * cov[3, 5])
        + j1 * (j0 * cov[4, 3] + j1 * cov[4, 4] + j2 * cov[4, 5])
        + j2 * (j0 * cov[5, 3] + j1 * cov[5, 4] + j2 * cov[5, 5])
    )
    s[S_HMAX] = lmax
    s[S_NDIST] = np.nan
    s[S_NSIG] = np.nan
    hdet = hxx * hyy - hxy * hxy
    # a peak ahead: the curvature is negative by two standard deviations, or, already
    # approaching one, still negative (hysteresis, so that noise does not flip the mode)
    s[S_HT] = -lmax / math.sqrt(vl) if vl > 0.0 else (math.inf if lmax < 0.0 else 0.0)
    sure = s[S_HT] > 2.0
    if not ((sure or (s[S_MODE] == MODE_NEWTON and lmax < 0.0)) and hdet > 0.0):
        return True, gx, gy, False, 0.0, 0.0
    # Newton step N = -H^-1 g and its spread by the delta method over gradient and curvature:
    # dN = -H^-1 (dg + dH N), so Cov N = H^-1 B Sigma B^T H^-1 with B = [[1, 0, Nx, Ny, 0],
    # [0, 1, 0, Nx, Ny]] over (g_x, g_y, h_xx, h_xy, h_yy). (The curvature's own uncertainty
    # matters: on a circle about the peak, gradient and curvature are confounded, the peak not.)
    i00, i01, i11 = hyy / hdet, -hxy / hdet, hxx / hdet
    nx = -(i00 * gx + i01 * gy)
    ny = -(i01 * gx + i11 * gy)
    b0 = (1.0, 0.0, nx, ny, 0.0)
    b1 = (0.0, 1.0, 0.0, nx, ny)
    s00 = s01 = s11 = 0.0
    for i in range(5):
        for j in range(5):
            cij = var * cov[1 + i, 1 + j]
            s00 += b0[i] * cij * b0[j]
            s01 += b0[i] * cij * b1[j]
            s11 += b1[i] * cij * b1[j]
    c00 = i00 * (i00 * s00 + i01 * s01) + i01 * (i00 * s01 + i01 * s11)
    c11 = i01 * (i01 * s00 + i11 * s01) + i11 * (i01 * s01 + i11 * s11)
    s[S_NDIST] = math.hypot(nx, ny)
    s[S_NSIG] = math.sqrt(max(c00 + c11, 0.0))
    return True, gx, gy, s[S_NDIST] < p[P_TRUST], nx, ny


@kernel
def _steer(p, s, t, heading, dx, dy, speed, beta):
    """Turn rate and speed that drive along ``(dx, dy)``, weaving ``beta`` about it."""
    ww = p[P_WWEAVE]
    ref = math.atan2(dy, dx) + beta * math.sin(ww * t)
    err = _wrap(ref - heading)
    if abs(err) > 0.5 * math.pi and s[S_OMEGA] != 0.0:
        # facing away: keep turning the way it already turns (near +-pi the error's sign
        # flips from sample to sample, and so would the turn)
        err = math.copysign(abs(err), s[S_OMEGA])
    w = p[P_KH] * err + beta * ww * math.cos(ww * t)
    return speed * max(0.0, math.cos(err)), w


@kernel
def _stop(p, s, t):
    """Stop; from here the smoothed reading, watched for re-arming, starts at the fitted
    level.
    """
    s[S_STOPPED] = 1.0
    s[S_STOP_TIME] = t
    s[S_YSTOP] = s[S_LEVEL]
    o = int(s[S_ACTIVE])
    for i in range(N_LQ):
        s[S_THSTOP + i] = s[o + LQ_THETA + i]
    s[S_EMA] = _stop_prediction(s)  # (the level itself, for a sensor that answers at once)
    s[S_EPRED] = s[S_EMA]
    s[S_ANCHORED] = 0.0
    s[S_STOP_SIGMA] = s[S_SIGMA]
    s[S_STOP_MISFIT] = math.sqrt(max(s[S_SIGMA] ** 2 - s[S_NOISE] ** 2, 0.0))
    s[S_YSTOP_SD] = s[S_SIGMA] * math.sqrt(max(s[int(s[S_ACTIVE]) + LQ_COV], 0.0))
    s[S_MODE] = MODE_STOPPED
    return True


@kernel
def _move(p, s, t, heading):
    """Dead reckoning since the last sample: the sensor's position, and every fit re-expressed
    about it and faded.
    """
    dx, dy = _dead_reckon(p, s, t, heading)
    # readings fade with age, and with the distance travelled unless the robot is circling
    # a peak (there the readings all lie within the orbit, local however long the path)
    # (circling a peak, the memory in time lengthens too: a flat, noisy peak needs minutes of
    # readings to be located, and a source that moves shows as misfit, where the local fit
    # takes over)
    circling = s[S_MODE] == MODE_NEWTON
    step = math.hypot(dx, dy)
    ell = _memory_length(p, s, 1.0, MEMORY_READINGS)
    travel = 0.0 if circling else step / ell
    tau = p[P_TAU] * (CIRCLING_MEMORY if circling else 1.0)
    forget = math.exp(-(t - s[S_PREV_T]) / tau - travel)
    lq_move(s, S_LQ, dx, dy, forget, s[S_WORK : S_WORK + LQ_WORK])
    # the shorter fits forget by distance even while circling: their readings stay within
    # their fraction of memory_length around the sensor (or LOCAL_READINGS at a slow clock)
    for o, fraction in ((S_LQ_LOCAL, LOCAL_MEMORY), (S_LQ_NEAR, NEAR_MEMORY)):
        ell_short = _memory_length(p, s, fraction, LOCAL_READINGS)
        fade = math.exp(-(t - s[S_PREV_T]) / tau - step / ell_short)
        lq_move(s, o, dx, dy, fade, s[S_WORK : S_WORK + LQ_WORK])
    s[S_PX] += dx
    s[S_PY] += dy
    if s[S_MODE] == MODE_NEWTON:  # the path travelled while approaching and circling
        s[S_NPATH] += step
    # where the reading that arrives next was taken, through the sensor's response
    h = t - s[S_PREV_T]
    px, py = s[S_PX], s[S_PY]
    path_push(s, S_PATH, t, px, py)
    age = s[S_AGE]
    qx, qy = path_at(s, S_PATH, t - s[S_DELAY] - age)
    have = s[S_FIT] > 0.0
    o = int(s[S_ACTIVE])
    rise, decay = p[P_RISE], p[P_DECAY]
    kept = response_step(s, S_RESP, qx, qy, px, py, dx, dy, h, rise, decay, s, o, have)
    undo_step(s, S_UNDO, kept, dx, dy)
    if p[P_ESTIMATE] > 0.0:
        for k in range(N_CAND):
            c = S_CANDS + k * CAND_SIZE
            lq_move(s, c + CA_FIT, dx, dy, forget, s[S_WORK : S_WORK + LQ_WORK])
            qx, qy = path_at(s, S_PATH, t - _candidate(p, k) - age)
            response_step(s, c + CA_RESP, qx, qy, px, py, dx, dy, h, rise, decay, s, o, have)


@kernel
def _memory_length(p, s, fraction, readings):
    """A fit's memory in distance: ``fraction`` of ``memory_length``, or longer for a sensor
    read so seldom that it would hold fewer than ``readings`` readings at cruise speed.
    """
    spacing = p[P_CRUISE] * p[P_VMAX] * s[S_PERIOD]
    return max(fraction * p[P_ELL], readings * spacing)


@kernel
def _candidate(p, k):
    """The delay estimate's ``k``-th hypothesis, s: ``N_CAND`` evenly from 0 to the longest."""
    return p[P_DMAX] * k / (N_CAND - 1)


@kernel
def _start_path(p, s, t):
    """The first reading: the path starts here, and every regressor settled at the sensor."""
    path_push(s, S_PATH, t, 0.0, 0.0)
    response_reset(s, S_RESP, 0.0, 0.0, 0.0, 0.0)
    for k in range(N_CAND):
        response_reset(s, S_CANDS + k * CAND_SIZE + CA_RESP, 0.0, 0.0, 0.0, 0.0)


@kernel
def _estimate_delay(p, s):
    """Every ``ESTIMATE_EVERY`` samples, the delay whose fit explains the readings best.

    That is the hypothesis of least residual variance, refined between its neighbours by a
    parabola. (On a circle a delay and a turned gradient explain the readings equally; a path
    that changes speed or curvature, as the exploration loops and the weave do, tells them
    apart.)
    """
    s[S_EST_AGE] += 1.0
    if s[S_EST_AGE] < ESTIMATE_EVERY:
        return
    s[S_EST_AGE] = 0.0
    work = s[S_WORK : S_WORK + LQ_WORK]
    v = s[S_CAND_VAR : S_CAND_VAR + N_CAND]
    raw = s[S_CAND_RAW : S_CAND_RAW + N_CAND]
    least = math.inf
    for k in range(N_CAND):
        c = S_CANDS + k * CAND_SIZE + CA_FIT
        if not (s[c + LQ_N] >= 4.0 * N_LQ and solve(s, c, PRIOR_LOADING, work)):
            return
        raw[k] = residual_variance(s, c)
        if not raw[k] == raw[k]:
            return
        least = min(least, raw[k])
    # scored only where some hypothesis fits to within the noise: where none does (a peak
    # narrower than the memory), the field's misfit, not the delay, ranks them
    if not least <= (MISFIT_RATIO * s[S_NOISE]) ** 2:
        return
    # each hypothesis's residual variance, smoothed over ESTIMATE_TIME (one fit's residuals
    # rank the hypotheses noisily; their mean over many fits does not)
    s[S_NSCORE] += 1.0
    gain = max(1.0 / s[S_NSCORE], min(1.0, ESTIMATE_EVERY * p[P_DT] / ESTIMATE_TIME))
    best, kb = math.inf, -1
    for k in range(N_CAND):
        v[k] += gain * (raw[k] - v[k])
        if v[k] < best:
            best, kb = v[k], k
    # the estimate moves only on evidence: the best hypothesis must explain the readings better
    # than the one nearest the estimate in use by SWITCH_EVIDENCE residual variances of
    # residual sum of squares (a likelihood ratio, not a coin's toss between near-equal fits)
    now = int(round(s[S_DELAY] / p[P_DMAX] * (N_CAND - 1)))
    now = max(0, min(N_CAND - 1, now))
    dof = s[S_CANDS + kb * CAND_SIZE + CA_FIT + LQ_N] - N_LQ
    if kb != now and not (v[now] - best) * dof > SWITCH_EVIDENCE * best:
        return
    step = 0.0
    if 0 < kb < N_CAND - 1:
        curv = v[kb - 1] - 2.0 * v[kb] + v[kb + 1]
        if curv > 0.0:
            step = max(-0.5, min(0.5, 0.5 * (v[kb - 1] - v[kb + 1]) / curv))
    s[S_DELAY] = _candidate(p, kb + step)


@kernel
def _smoothing_gain(s):
    """The smoothed reading's gain per reading: a time constant of SMOOTHING_TIME at the
    readings' period (a sensor read more slowly than the clock is smoothed over as long, not
    over as many readings).
    """
    return min(1.0, s[S_PERIOD] / SMOOTHING_TIME)


@kernel
def _read(p, s, t, y):
    """A valid reading into the fits, the noise estimate and the smoothed reading (and,
    stopped, the smoothed reading the fit at the stop expects: a lagging sensor still settles).
    """
    if s[S_READY] == 0.0:
        s[S_READY] = 1.0
        s[S_YREF] = y
        _start_path(p, s, t)
    else:  # a sensor read more slowly than the clock (or losing readings) spaces them out
        s[S_PERIOD] += PERIOD_GAIN * (t - s[S_TREAD] - s[S_PERIOD])
    s[S_TREAD] = t
    _take_reading(p, s, y - s[S_YREF])
    _track_noise(p, s, y)
    alpha = _smoothing_gain(s)  # the smoothed reading watched while stopped
    if s[S_EMA] != s[S_EMA]:
        s[S_EMA] = y
    else:
        s[S_EMA] += alpha * (y - s[S_EMA])
    if s[S_STOPPED] > 0.0:
        s[S_EPRED] += alpha * (_stop_prediction(s) - s[S_EPRED])
        # once the sensor and the smoothed reading have settled, the reading itself is the
        # level to watch: the fit's level at the stop can be off by more than its standard
        # error (a quadratic smoothed over a peak it does not quite fit)
        settled = _answer_time(p, s) + SETTLE_RISES * SMOOTHING_TIME
        if s[S_ANCHORED] == 0.0 and t - s[S_STOP_TIME] >= settled:
            shift = s[S_EMA] - s[S_EPRED]
            s[S_THSTOP + TH_F] += shift
            s[S_EPRED] += shift
            s[S_YSTOP_SD] = s[S_STOP_SIGMA] * math.sqrt(alpha / (2.0 - alpha))
            s[S_ANCHORED] = 1.0


@kernel
def _answer_time(p, s):
    """How long the sensor takes to answer a change, s: its delay and three rise times."""
    return SETTLE_RISES * p[P_RISE] + s[S_DELAY]


@kernel
def _stop_prediction(s):
    """The reading the fit at the stop predicts now (the sensor still: the response settling)."""
    pred = s[S_YREF]
    for i in range(N_LQ):
        pred += s[S_THSTOP + i] * s[S_RESP + RE_PHI + i]
    return pred


@kernel
def _rearm(p, s, y):
    """Stopped with a valid reading (stop mode ``rearm``): start afresh if the smoothed reading
    has left the level at the stop by more than ``rearm_sigmas`` of its standard error.
    Returns whether it re-armed.
    """
    # the smoothed reading's standard error, sigma sqrt(alpha / (2 - alpha)), and the
    # fitted level's at the stop
    alpha = _smoothing_gain(s)
    se = math.hypot(s[S_STOP_SIGMA] * math.sqrt(alpha / (2.0 - alpha)), s[S_YSTOP_SD])
    if s[S_ANCHORED] == 0.0:
        # (still settling, the reading is watched against the fit's prediction of it, which
        # is off by as much as the model misfits: no averaging removes that)
        se = math.hypot(se, s[S_STOP_MISFIT])
    se = max(se, RESOLUTION * (s[S_YMAX] - s[S_YMIN]))  # a noise-free field
    if not abs(s[S_EMA] - s[S_EPRED]) > p[P_REARM] * se:
        return False
    s[S_STOPPED] = 0.0
    s[S_REARMS] += 1.0
    for o in FITS:
        lq_reset(s, o)
    for k in range(N_CAND):
        lq_reset(s, S_CANDS + k * CAND_SIZE + CA_FIT)
    s[S_NSCORE] = 0.0
    s[S_YREF] = y
    s[S_YMIN], s[S_YMAX] = 0.0, 0.0
    s[S_BEST] = -np.inf
    s[S_SIGMA] = np.nan
    undo_reset(s, S_UNDO)
    return True


@kernel
def _final_move(p, s, t, heading, newton, nx, ny, cruise):
    """The last move: turn on the spot towards the estimated peak, drive the robot's centre (the
    sensor is sensor_offset ahead of it) onto it, stop. On the way the estimate keeps improving
    (its error from the curvature's shrinks with the distance): the target follows it, within
    the certified radius. Returns ``(v, w)``.
    """
    v, w = 0.0, 0.0
    if newton and math.hypot(s[S_PX] + nx - s[S_TX], s[S_PY] + ny - s[S_TY]) < p[P_RSTOP]:
        s[S_TX], s[S_TY] = s[S_PX] + nx, s[S_PY] + ny
    off = p[P_OFFSET]
    tx = s[S_TX] - (s[S_PX] - off * math.cos(heading))
    ty = s[S_TY] - (s[S_PY] - off * math.sin(heading))
    dist = math.hypot(tx, ty)
    err = _wrap(math.atan2(ty, tx) - heading)
    aligned = abs(err) < FINAL_ALIGN
    if dist < FINAL_TOLERANCE or (aligned and dist > s[S_TDIST] + FINAL_TOLERANCE):
        _stop(p, s, t)
    else:
        if aligned:
            s[S_TDIST] = dist
            v = min(0.25 * cruise, dist / p[P_DT])
        w = p[P_KH] * err
    return v, w


@kernel
def _round_speed(p, speed):
    """``speed``, or less on the orbit radius: no faster round than the sensor answers (a turn
    rate of at most 1 / its rise time; a faster one the response smooths away).
    """
    return min(speed, p[P_ORBIT] / max(p[P_RISE], 1e-300))


@kernel
def _approach(p, s, t, heading, nx, ny, cruise):
    """Towards the estimated peak, slowing as it nears, then circling it at the orbit radius
    (readings all round the peak pin it down). Returns ``(v, w)``.
    """
    s[S_MODE] = MODE_NEWTON
    d = s[S_NDIST]
    orbit = p[P_ORBIT]
    if d > orbit:  # approach the estimated peak, slowing as it nears
        speed = min(cruise, max(d / p[P_TAPP], 0.25 * cruise))
        return _steer(p, s, t, heading, nx, ny, speed, p[P_BETA])
    # circle it at the orbit radius
    if d > 1e-9:
        rx, ry = -nx / d, -ny / d
    else:
        rx, ry = math.cos(heading), math.sin(heading)
    k = (orbit - d) / orbit
    return _steer(p, s, t, heading, -ry + k * rx, rx + k * ry, _round_speed(p, 0.5 * cruise), 0.0)


@kernel
def _certify(p, s, gx, gy, nx, ny):
    """While approaching: count the samples in a row with the evidence to stop, and after
    ``confirm_samples`` of them, or the sensor's settling time's worth if longer (unless the
    stop mode is ``never``), begin the final move.
    """
    d = s[S_NDIST]
    orbit = p[P_ORBIT]
    # the evidence to stop: the peak is located within stop_radius with 95 %
    # confidence, and the level it predicts there, f + g.N / 2, is as high as the best
    # smoothed reading seen (within the noise): the reading can no longer improve
    lev_sd = s[S_SIGMA] * math.sqrt(max(s[int(s[S_ACTIVE]) + LQ_COV], 0.0))
    peak = s[S_LEVEL] + 0.5 * (gx * nx + gy * ny)
    # (and the readings go all round it: at least one orbit's length travelled, so that
    # no fit of a short arc, however exact, can stop the robot)
    here = (
        s[S_BLOCKED] == 0.0  # (not held back: no peak certified at an obstacle's face)
        and d < orbit * 1.5
        and 2.0 * s[S_NSIG] < p[P_RSTOP]
        and s[S_NPATH] >= 2.0 * math.pi * orbit
        and peak + 2.0 * lev_sd + 2.0 * s[S_SIGMA] >= s[S_BEST]
        # (and the fit explains the readings: a quadratic that misfits a lit patch bounded by
        # shadows can put a confident peak in it)
        and not _misfits(s)
    )
    s[S_CONFIRM] = s[S_CONFIRM] + 1.0 if here else 0.0
    # (and for as long as the sensor takes to answer: a reading that contradicts the stop
    # arrives that late)
    confirm = max(p[P_CONFIRM], _answer_time(p, s) / p[P_DT])
    if int(p[P_STOPMODE]) != STOP_NEVER and s[S_CONFIRM] >= confirm:
        s[S_MODE] = MODE_FINAL
        s[S_TX], s[S_TY] = s[S_PX] + nx, s[S_PY] + ny
        s[S_TDIST] = math.inf
        s[S_YSTOP_SD] = lev_sd


@kernel
def _follow(p, s, t, heading, gx, gy, cruise):
    """Up the fitted gradient, as fast as its t-value allows. Returns ``(v, w)``."""
    s[S_MODE] = MODE_GRADIENT
    s[S_CONFIRM] = 0.0
    s[S_NPATH] = 0.0
    speed = cruise * min(1.0, s[S_TVAL] / (1.2 * p[P_CONF]))
    # the curvature along the gradient, if negative, says where the reading peaks on
    # this line (|g| / |k|): slow down before it rather than overshoot at cruise speed
    oa = int(s[S_ACTIVE])
    th = s[oa + LQ_THETA : oa + LQ_THETA + N_LQ]
    gn = math.hypot(gx, gy)
    ux, uy = gx / gn, gy / gn
    k = th[TH_HXX] * ux * ux + 2.0 * th[TH_HXY] * ux * uy + th[TH_HYY] * uy * uy
    if k < 0.0:
        speed = min(speed, max(gn / -k / p[P_TAPP], 0.25 * cruise))
    # a gradient known well needs less weave to keep its cross component observable
    # (and a weave costs speed on a wide robot, whose wheels share the speed limit)
    beta = p[P_BETA] * min(1.0, 2.0 * p[P_CONF] / s[S_TVAL])
    return _steer(p, s, t, heading, gx, gy, speed, beta)


@kernel
def _misfits(s):
    """Whether the fit in use misfits: its residual well above the sensor's noise (and above
    the rounding of a noise-free field's).
    """
    floor = RESOLUTION * (s[S_YMAX] - s[S_YMIN])
    return s[S_SIGMA] > max(MISFIT_RATIO * s[S_NOISE], floor)


@kernel
def _note_best(p, s, t):
    """The best smoothed reading seen (readings, not fits: a misfit is no peak), and where it
    was taken: the smoothed reading peaks after the sensor has passed the peak, by the
    sensor's delay and the mean lags of its response and of the smoothing.
    """
    if not s[S_EMA] > s[S_BEST]:
        return
    s[S_BEST] = s[S_EMA]
    alpha = _smoothing_gain(s)
    lag = s[S_DELAY] + s[S_AGE] + p[P_RISE] + (1.0 - alpha) / alpha * s[S_PERIOD]
    s[S_BEST_X], s[S_BEST_Y] = path_at(s, S_PATH, t - lag)
    s[S_BEST_T] = t


@kernel
def _worth_return(p, s, t, dx, dy):
    """Whether the best reading's place, ``(dx, dy)`` away, is worth going back to: off the
    orbit around the sensor, the reading there well above the first (a climb), and noted
    within the last RETURN_READINGS readings.
    """
    climbed = s[S_BEST] > s[S_YREF] + RETURN_CLIMB * s[S_NOISE]
    recent = t - s[S_BEST_T] < RETURN_READINGS * s[S_PERIOD]
    # (and not while a shadow's readings are kept out of the fit: its edge is the edge
    # follower's)
    shade = s[S_LOWRUN] > 0.0
    return climbed and recent and not shade and math.hypot(dx, dy) > p[P_ORBIT]


@kernel
def _return(p, s, t, heading, dx, dy, cruise):
    """No fit explains the readings and none says which way is up (near a peak that no
    quadratic fits over the readings' spacing: a light hung low, a slow clock): back towards
    where the best reading was taken, ``(dx, dy)`` away, at RETURN_SPEED of cruise, where
    exploring would loop away from it. Returns ``(v, w)``.
    """
    s[S_MODE] = MODE_RETURN
    s[S_CONFIRM] = 0.0
    s[S_NPATH] = 0.0
    return _steer(p, s, t, heading, dx, dy, RETURN_SPEED * cruise, 0.0)


@kernel
def _explore(p, s, usable, cruise):
    """Loops of radius explore_radius whose speed varies, so that they precess and excite every
    direction (a pure circle cannot tell curvature from gradient). Returns ``(v, w)``.
    """
    s[S_MODE] = MODE_EXPLORE
    s[S_CONFIRM] = 0.0
    s[S_NPATH] = 0.0
    ve = EXPLORE_SPEED * cruise
    radius = p[P_REXP]
    if usable and s[S_HMAX] < 0.0:
        # where the curvature is already negative the robot is near a peak: small loops,
        # at the orbit radius, keep it there while the evidence builds up
        radius = p[P_ORBIT]
        ve = _round_speed(p, ve)
    s[S_EPHASE] += p[P_DT] * p[P_WWEAVE]
    v = ve * (1.0 + 0.5 * math.sin(s[S_EPHASE]))
    w = ve / radius
    return v, w


@kernel
def _watch_boundary(p, s, t, heading, usable, gx, gy, newton, nx, ny, obst):
    """Blocked on the way up, start following the boundary, on the side nearer the way up: an
    obstacle's (the safety layer held it back for ``BLOCK_SAMPLES`` samples, the nearest return
    ahead of the way up) or a shadow's edge (``EDGE_RUN`` readings in a row far below the fit).
    Following, leave once the reading is better than where it was blocked and the way up
    leads away from the boundary; with no better reading for ``follow_patience`` s change side,
    and after ``MAX_FLIPS`` changes stop following for as long (a bug algorithm's rules, with
    the reading in place of a known goal).
    """
    asked = s[S_ASK_V]
    held_back = s[S_GUARD] >= 1.0 and asked > 0.0 and s[S_V] < 0.5 * asked
    s[S_BLOCKED] = s[S_BLOCKED] + 1.0 if held_back else 0.0
    near = s[S_GAP] < FREE_GAP and obst == obst
    noise = s[S_NOISE] if s[S_NOISE] == s[S_NOISE] else 0.0
    up = math.atan2(ny, nx) if newton else math.atan2(gy, gx)
    if s[S_MODE] == MODE_FOLLOW:
        if s[S_EDGE] > 0.0 and s[S_BLOCKED] >= BLOCK_SAMPLES and near:
            s[S_EDGE] = 0.0  # an obstacle on the shadow's edge: follow the obstacle
        if s[S_EMA] > s[S_FBEST] + 2.0 * noise:
            s[S_FBEST], s[S_FBEST_T] = s[S_EMA], t
        elif t - s[S_FBEST_T] > p[P_PATIENCE]:
            s[S_FLIPS] += 1.0
            s[S_SIDE] = -s[S_SIDE]
            s[S_FBEST_T] = t
            if s[S_FLIPS] > MAX_FLIPS:
                s[S_SUPPRESS] = t + p[P_PATIENCE]
                s[S_MODE] = MODE_EXPLORE
                return
        if not (s[S_EMA] > s[S_YBLOCK] + 2.0 * noise and usable):
            return
        if s[S_EDGE] > 0.0:  # lit again, the way up not into the dark side
            dark = heading - s[S_SIDE] * 0.5 * math.pi
            if s[S_YLAST] >= s[S_YEDGE] and abs(_wrap(up - dark)) > LEAVE_ANGLE:
                s[S_MODE] = MODE_GRADIENT
        elif not near or abs(_wrap(up - obst)) > LEAVE_ANGLE:
            s[S_MODE] = MODE_GRADIENT
        return
    if s[S_MODE] != MODE_GRADIENT and s[S_MODE] != MODE_NEWTON:
        return
    if not usable or t < s[S_SUPPRESS]:
        return
    if s[S_BLOCKED] >= BLOCK_SAMPLES and near:
        s[S_EDGE] = 0.0
        rel = _wrap(obst - up)
    elif s[S_LOWRUN] >= EDGE_RUN:
        s[S_EDGE] = 1.0
        rel = _wrap(heading - up)  # the dark side lies ahead
    else:
        return
    if abs(rel) >= 0.5 * math.pi:
        return  # held back by something off the way up
    s[S_MODE] = MODE_FOLLOW
    s[S_SIDE] = -1.0 if rel > 0.0 else 1.0  # moving along obst + side pi/2, nearer the way up
    s[S_YBLOCK] = s[S_EMA]
    s[S_FBEST], s[S_FBEST_T] = s[S_EMA], t
    s[S_FLIPS] = 0.0
    s[S_FOLLOWS] += 1.0
    s[S_CONFIRM] = 0.0


@kernel
def _follow_boundary(p, s, heading, obst, cruise):
    """Along the boundary with it on the chosen side: an obstacle's ``follow_gap`` beyond the
    safety layer's keep distance (round a corner where it is lost), a shadow's edge by turning
    away from the dark side while in it and towards it while lit. Returns ``(v, w)``.
    """
    speed = FOLLOW_SPEED * cruise
    side = s[S_SIDE]
    if s[S_EDGE] > 0.0:
        dark = s[S_YLAST] < s[S_YEDGE]
        return speed, (side if dark else -side) * speed / EDGE_RADIUS
    if not (s[S_GAP] < FREE_GAP and obst == obst):
        return speed, -side * speed / CORNER_RADIUS
    pull = max(-math.pi / 3.0, min(math.pi / 3.0, GAP_GAIN * (s[S_GAP] - p[P_FGAP])))
    err = _wrap(obst + side * (0.5 * math.pi - pull) - heading)
    return speed * max(0.0, math.cos(err)), p[P_KH] * err


@kernel
def _sample(p, s, xc, t, y, heading, held):
    valid, y = accept_measurement(s, y, S_YLAST, S_DROPOUTS)
    if valid and abs(y) > HUGE:
        valid = False
        s[S_DROPOUTS] += 1.0
    if heading != heading:  # no heading measured: integrate our own turn-rate command
        heading = (
            s[S_HEADING] + s[S_OMEGA] * (t - s[S_PREV_T]) if s[S_HAVE_PREV] > 0.0 else s[S_HEADING]
        )
    if s[S_HAVE_PREV] > 0.0 and s[S_READY] > 0.0:
        _move(p, s, t, heading)
    # the nearest return the safety layer saw at the last sample, in this frame (NaN: none)
    obst = s[S_HEADING] + s[S_BEARING]
    s[S_HEADING] = heading
    if valid:  # (the noise's differences skip a missing reading: a sensor slower than the clock)
        _read(p, s, t, y)
    # (stopped, every hypothesis puts a reading at the same place: the readings say nothing of
    # the delay, and their hypotheses' residuals drift apart on the memory of the way in alone)
    if valid and p[P_ESTIMATE] > 0.0 and s[S_STOPPED] == 0.0:
        _estimate_delay(p, s)
    usable, gx, gy, newton, nx, ny = _evidence(p, s)
    stopped = s[S_STOPPED] > 0.0
    if stopped and int(p[P_STOPMODE]) == STOP_REARM and valid and _rearm(p, s, y):
        stopped, usable, newton = False, False, False
    v, w = 0.0, 0.0
    if stopped:
        s[S_MODE] = MODE_STOPPED
    elif s[S_READY] > 0.0:
        cruise = p[P_CRUISE] * p[P_VMAX]
        if valid:
            _note_best(p, s, t)
        _watch_boundary(p, s, t, heading, usable, gx, gy, newton, nx, ny, obst)
        dbx, dby = s[S_BEST_X] - s[S_PX], s[S_BEST_Y] - s[S_PY]
        if s[S_MODE] == MODE_FINAL:
            v, w = _final_move(p, s, t, heading, newton, nx, ny, cruise)
        elif s[S_MODE] == MODE_FOLLOW:
            v, w = _follow_boundary(p, s, heading, obst, cruise)
        elif newton:
            v, w = _approach(p, s, t, heading, nx, ny, cruise)
            _certify(p, s, gx, gy, nx, ny)
        elif usable and s[S_TVAL] >= p[P_CONF]:
            v, w = _follow(p, s, t, heading, gx, gy, cruise)
        elif usable and _misfits(s) and _worth_return(p, s, t, dbx, dby):
            v, w = _return(p, s, t, heading, dbx, dby, cruise)
        else:
            v, w = _explore(p, s, usable, cruise)
    v, w, _, _, _, _ = drive_command(v, w, 1.0, p[P_SEP], p[P_VMAX], p[P_WMAX], p[P_QUANT])
    if not (abs(v) < math.inf and abs(w) < math.inf):  # never a non-finite command
        v, w = 0.0, 0.0
    s[S_V], s[S_OMEGA] = v, w
    s[S_ASK_V] = v
    s[S_HAVE_PREV] = 1.0
    s[S_PREV_T] = t


@kernel
def _command(p, s, xc, t, y):
    # a sampled-data design: the continuous clock holds its command too
    return s[S_V], s[S_OMEGA]


@kernel
def _deriv(p, s, xc, t, y):
    return 0.0, 0.0, 0.0, 0.0


@kernel
def _log(p, s, xc, row):
    row[L_MEASUREMENT] = s[S_YLAST]
    row[L_LEVEL] = s[S_LEVEL]
    row[L_SIGMA] = s[S_SIGMA]
    row[L_TVAL] = s[S_TVAL]
    row[L_GX] = s[S_GX]
    row[L_GY] = s[S_GY]
    row[L_HMAX] = s[S_HMAX]
    row[L_NDIST] = s[S_NDIST]
    row[L_NSIG] = s[S_NSIG]
    row[L_MODE] = s[S_MODE]
    row[L_STOPPED] = s[S_STOPPED]
    row[L_STOP_TIME] = s[S_STOP_TIME]
    row[L_DROPOUTS] = s[S_DROPOUTS]
    row[L_OUTLIERS] = s[S_OUTLIERS]
    row[L_REARMS] = s[S_REARMS]
    row[L_PX] = s[S_PX]
    row[L_PY] = s[S_PY]
    row[L_BEST] = s[S_BEST]
    row[L_NOISE] = s[S_NOISE]
    row[L_HT] = s[S_HT]
    active = s[S_ACTIVE]
    row[L_LOCAL] = 0.0 if active == S_LQ else (1.0 if active == S_LQ_LOCAL else 2.0)
    row[L_FOLLOWS] = s[S_FOLLOWS]
    row[L_GAP] = s[S_GAP] if s[S_GAP] < np.inf else np.nan  # (NaN: no return near)
    row[L_DELAY] = s[S_DELAY]
    row[L_EDGE] = 1.0 if s[S_MODE] == MODE_FOLLOW and s[S_EDGE] > 0.0 else 0.0


KERNELS = ControllerKernels(_init, _sample, _command, _deriv, _log, N_STATE, 0, len(SIGNALS))


class Robust(Controller):
    """Seek from anywhere: local quadratic fit, gradient and Newton steering, stop on evidence.

    ``Robust(sample_time=0.1, max_speed=0.22)`` is a complete setting; a scenario or the ROS
    node fills in the robot's limits. ``signals``: the fitted ``level``, noise ``sigma``,
    gradient (``grad_x``, ``grad_y``) and its ``t_value``, the largest curvature
    ``hess_max``, the Newton distance to the estimated peak and its spread, the ``mode``
    (0 explore, 1 gradient, 2 approach, 3 stopped, 4 final move, 5 following a boundary, 6
    back to the best reading's place), stop flag and time, dropouts, skipped outliers,
    re-arms, the dead-reckoned sensor position, ``local_fit`` (the fit in use: 0 the long, 1
    the local, 2 the nearest) and ``shadow_edge`` (1 while following a shadow's edge).
    """

    name = "robust"
    summary = (
        "ours: local quadratic fit, gradient/Newton steering within the robot's limits, "
        "stop on evidence, re-arm"
    )
    Params = RobustParams
    kernels = KERNELS
    signal_names = SIGNALS

    @classmethod
    def robot_defaults(cls, robot: Any) -> dict[str, float]:
        """The parameters a robot supplies when a setting leaves them out."""
        out = {"sensor_offset": float(getattr(robot, "sensor_offset", 0.0))}
        if hasattr(robot, "max_linear"):
            out.update(
                max_speed=float(robot.max_linear),
                max_turn_rate=float(robot.max_angular),
                wheel_separation=float(robot.wheel_separation),
                command_quantisation=float(robot.quantisation),
            )
        elif getattr(robot, "rated_speed", None):
            out["max_speed"] = float(robot.rated_speed)
        return out

    @classmethod
    def sensor_defaults(
        cls, delay: float | None, response: tuple[float, float]
    ) -> dict[str, float]:
        """The sensor's delay (None: left to the estimate) and response."""
        out = {"sensor_rise_time": response[0], "sensor_decay_time": response[1]}
        if delay is not None:
            out["sensor_delay"] = delay
        return out

    @classmethod
    def check(cls, params: ParamsModel) -> None:
        super().check(params)
        assert isinstance(params, RobustParams)
        delay = params.sensor_delay
        span = path_span(params.sample_time)
        if isinstance(delay, float | int) and delay > span:
            raise ParameterError(
                cls.__name__,
                "sensor_delay",
                delay,
                f"at most {span:g} s at sample_time = {params.sample_time:g} s (the design "
                f"keeps {RING - 2} samples of its path)",
            )

    @classmethod
    def pack(cls, params: RobustParams) -> np.ndarray:
        r = params.resolved()
        beta = params.weave_amplitude
        if r["wheel_separation"] > 0.0:
            # the weave turns at about beta * w_weave, which a wheeled robot pays for in forward
            # speed (its wheels share max_speed): keep that cost under WEAVE_COST
            turn_cost = r["weave_frequency"] * 0.5 * r["wheel_separation"] / r["max_speed"]
            beta = min(beta, WEAVE_COST / turn_cost)
        return PARAMS.pack(
            dt=params.sample_time,
            **r,
            cruise_fraction=params.cruise_fraction,
            # loops no faster than the sensor answers (a turn rate of at most 1 / its rise
            # time), for the same reason
            explore_radius=max(
                params.explore_radius,
                EXPLORE_SPEED * params.cruise_fraction * r["max_speed"] * r["sensor_rise_time"],
            ),
            memory_time=params.memory_time,
            memory_length=params.memory_length,
            confidence=params.confidence,
            weave_amplitude=beta,
            heading_gain=params.heading_gain,
            approach_time=params.approach_time,
            trust_radius=params.trust_radius,
            stop_radius=params.stop_radius,
            orbit_radius=params.orbit_radius,
            confirm_samples=params.confirm_samples,
            rearm_sigmas=params.rearm_sigmas,
            outlier_sigmas=params.outlier_sigmas,
            stop_mode=STOP_MODES.index(params.stop_mode),
            follow_gap=params.follow_gap,
            follow_patience=params.follow_patience,
            # (an estimate looks no further back than the path it keeps)
            max_sensor_delay=min(params.max_sensor_delay, path_span(params.sample_time)),
        )

    @property
    def stopped(self) -> bool:
        return bool(self.s[S_STOPPED] > 0)
