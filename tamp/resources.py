"""Where the shipped files live: the Drake models (URDF/SDF templates) every domain's world loads."""
from __future__ import annotations

from pathlib import Path

MODELS = Path(__file__).resolve().parent.parent / "drake_models"
