"""The one compilation policy for every kernel, so all compiled code shares the same flags.

``error_model="numpy"`` drops the per-division zero checks of Python semantics (a division by
zero gives inf/nan, which the kernels guard against explicitly); ``cache=True`` keeps compiled
code across processes.
"""

from __future__ import annotations

import numba as nb

kernel = nb.njit(cache=True, error_model="numpy")
inline_kernel = nb.njit(cache=True, error_model="numpy", inline="always")
