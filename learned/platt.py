"""Platt scaling of a value in (0, 1): p = sigmoid(a * logit(v) + b), what the sampler applies to V(h) and
`learned.calibrate` fits (kept apart so the sampler does not import the calibration command)."""
from __future__ import annotations

import math

import numpy as np

EPS = 1e-6


def logit(p: np.ndarray) -> np.ndarray:
    p = np.clip(np.asarray(p, float), EPS, 1 - EPS)
    return np.log(p / (1 - p))


def apply_platt(value: float, calibration: dict | None) -> float:
    """The calibrated value (the raw one without a calibration)."""
    if not calibration:
        return value
    z = calibration["a"] * float(logit(value)) + calibration["b"]
    return 1 / (1 + math.exp(-z))
