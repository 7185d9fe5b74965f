"""Sensors: what the robot measures.

For now additive Gaussian noise and random dropouts (a dropout is a NaN sample: the controller
gets no measurement and predicts only). Noise is drawn up front from an explicit
``numpy.random.Generator`` so a seed fixes a run bit for bit, in the object path and the compiled
path alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .errors import ParameterError


@dataclass(frozen=True)
class MeasurementNoise:
    """Additive white Gaussian noise of standard deviation ``std`` (field units) and dropouts.

    Parameters
    ----------
    std
        Standard deviation of the noise added to every sample (>= 0).
    dropout_probability
        Probability in [0, 1) that a sample is lost (delivered as NaN).
    """

    std: float = 0.0
    dropout_probability: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.std) and self.std >= 0):
            raise ParameterError("MeasurementNoise", "std", self.std,
                                 "a finite number >= 0 (field units)")
        if not (0.0 <= self.dropout_probability < 1.0):
            raise ParameterError("MeasurementNoise", "dropout_probability",
                                 self.dropout_probability, "a probability in [0, 1)")

    def draw(self, rng: np.random.Generator, n: int) -> NDArray[np.float64]:
        """``n`` additive noise samples, NaN where the sample is dropped."""
        out = rng.standard_normal(n) * self.std if self.std > 0 else np.zeros(n)
        if self.dropout_probability > 0:
            out[rng.random(n) < self.dropout_probability] = np.nan
        return out

    def to_config(self) -> dict:
        return {"std": self.std, "dropout_probability": self.dropout_probability}
