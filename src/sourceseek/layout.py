"""Named layouts of packed arrays: a design's state, its packed parameters, its logged row.

The kernels index plain float arrays (numba compiles an integer constant into the code), so a
layout is declared once, slot by slot, each line naming the constant and the slot together::

    STATE = Layout(after=COMMON_STATE)  # after the slots every GEKF design shares
    S_J = STATE.slot("J")
    S_WORK = STATE.block("work", 72)   # a block of 72 slots, one name
    N_STATE = STATE.size

The names (``STATE.names``) are the state's (and a log's are its signal names); the size is
counted, never written by hand; a name declared twice is an error at import.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray


class Layout:
    """Consecutive slots of a packed array, declared in order: from 0, or continuing the layout
    ``after`` (whose names it starts with: a design's own slots after the ones it shares).
    """

    def __init__(self, after: Layout | None = None) -> None:
        self.size: int = 0 if after is None else after.size
        self._names: list[str] = [] if after is None else list(after._names)
        self._offsets: dict[str, int] = {} if after is None else dict(after._offsets)
        self._widths: dict[str, int] = {} if after is None else dict(after._widths)

    def slot(self, name: str) -> int:
        """The offset of a new one-float slot called ``name``."""
        return self.block(name, 1)

    def block(self, name: str, width: int) -> int:
        """The offset of a new block of ``width`` floats called ``name``."""
        if name in self._names:
            raise ValueError(f"layout: {name!r} is declared twice")
        if width < 1:
            raise ValueError(f"layout: block {name!r} needs a width >= 1, got {width}")
        offset = self.size
        self._names.append(name)
        self._offsets[name] = offset
        self._widths[name] = width
        self.size += width
        return offset

    def slots(self, *names: str) -> int:
        """The offset of the first of consecutive one-float slots, one per name (a vector whose
        entries have names of their own, such as logged components).
        """
        first = self.size
        for name in names:
            self.slot(name)
        return first

    @property
    def names(self) -> tuple[str, ...]:
        """Every slot's or block's name, in order."""
        return tuple(self._names)

    def offset(self, name: str) -> int:
        """Where the slot or block ``name`` starts."""
        return self._offsets[name]

    def pack(self, **values: float | Sequence[float]) -> NDArray[np.float64]:
        """The packed array, one value per name (a block's: ``width`` values), every name and no
        other: an array packed from keywords cannot put a value in the wrong slot.
        """
        missing, extra = set(self._names) - set(values), set(values) - set(self._names)
        if missing or extra:
            raise ValueError(f"layout: pack needs every slot: missing {missing}, unknown {extra}")
        out = np.zeros(self.size)
        for name, value in values.items():
            i, width = self._offsets[name], self._widths[name]
            v = np.asarray(value, dtype=float)
            if v.shape != (() if width == 1 else (width,)):
                raise ValueError(f"layout: {name!r} takes {width} value(s), got shape {v.shape}")
            out[i : i + width] = v
        return out

    def __repr__(self) -> str:
        return f"Layout(size={self.size}, names={self.names})"
