"""The one compilation policy for every kernel, so all compiled code shares the same flags.

``error_model="numpy"`` drops the per-division zero checks of Python semantics (a division by
zero gives inf/nan, which the kernels guard against explicitly); ``cache=True`` keeps compiled
code across processes.
"""

from __future__ import annotations

import numba as nb

kernel = nb.njit(cache=True, error_model="numpy")
inline_kernel = nb.njit(cache=True, error_model="numpy", inline="always")
# The shared closed loop takes the design's kernels as arguments. It is inlined (at numba IR
# level) into each design's wrapper ``_run``: a real call would pass the kernels as run-time
# pointers, which numba cannot cache, so every process would compile the loop again.
loop_kernel = inline_kernel
