"""Error types: every bad input fails with a message naming the problem and the fix."""

from __future__ import annotations

from typing import Any


class SourceseekError(Exception):
    """Base class for errors raised by sourceseek on bad input."""


class ParameterError(SourceseekError, ValueError):
    """An invalid parameter value, named with its owner and the allowed values."""

    def __init__(self, owner: str, name: str, value: Any, allowed: str) -> None:
        self.owner, self.name, self.value, self.allowed = owner, name, value, allowed
        super().__init__(f"{owner}: invalid {name} = {value!r}; allowed: {allowed}")


class UnknownNameError(SourceseekError, KeyError):
    """An unknown scenario, controller or option name, listed with the known ones."""

    def __init__(self, what: str, name: str, known: list[str]) -> None:
        self.what, self.name, self.known = what, name, known
        super().__init__(f"unknown {what} {name!r}; known: {', '.join(sorted(known))}")

    def __str__(self) -> str:  # KeyError would otherwise quote the message
        return str(self.args[0])


class ScenarioError(SourceseekError, ValueError):
    """A scenario file that cannot be read or does not validate."""
