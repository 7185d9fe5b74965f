"""One base for every validated settings model (scenarios, design parameters, the ROS node's
file): unknown keys fail, numbers must be finite, a number is never made out of a string or a
boolean and a boolean never out of a number or a string (``sample_time = "0.1"``, ``duration =
true`` and ``use_sim_time: 1`` fail, naming the key).
"""

from __future__ import annotations

import types
import typing
from typing import Any

from pydantic import BaseModel, ConfigDict, model_validator


def _leaf_types(ann: Any) -> set[Any]:
    if typing.get_origin(ann) is typing.Literal:
        return {str}
    args = typing.get_args(ann)
    if typing.get_origin(ann) is typing.Annotated:
        return _leaf_types(args[0])
    if not args:
        return {ann}
    out: set[Any] = set()
    for a in args:
        if a is not Ellipsis:
            out |= _leaf_types(a)
    return out


def numeric(ann: Any) -> bool:
    """Whether a field holds numbers only (possibly in tuples or lists, possibly None)."""
    leaves = _leaf_types(ann) - {types.NoneType}
    return bool(leaves) and leaves <= {float, int}


def _has_text_or_bool(value: Any) -> bool:
    if isinstance(value, str | bool):
        return True
    if isinstance(value, list | tuple):
        return any(_has_text_or_bool(v) for v in value)
    return False


class StrictModel(BaseModel):
    """A frozen model that refuses unknown keys, non-finite numbers and coerced numbers."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

    @model_validator(mode="before")
    @classmethod
    def _no_coercion(cls, data: Any) -> Any:
        if isinstance(data, dict):
            for name, field in cls.model_fields.items():
                value = data.get(name)
                if value is not None and numeric(field.annotation) and _has_text_or_bool(value):
                    raise ValueError(
                        f"{name}: must be a number, not {type(value).__name__} {value!r}"
                    )
                if (
                    value is not None
                    and _leaf_types(field.annotation) - {types.NoneType} == {bool}
                    and not isinstance(value, bool)
                ):
                    raise ValueError(
                        f"{name}: must be true or false, not {type(value).__name__} {value!r}"
                    )
        return data
