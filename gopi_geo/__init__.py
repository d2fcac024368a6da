"""gopi-geo: where, in 3D, does this piece of furniture go in this photo?

Public API (frames and units: world z up, OpenCV camera, metres, radians). The placer names
(place, place_case, Placer, PlacerConfig) import the geometry stack lazily on first use.
"""
from .errors import GopiInputError
from .io import Case, Reference, load_case, load_reference, save_case
from .types import Camera, Candidate, FurniturePrior, FurnitureView, Placement, Pose, SceneObservation, wrap_angle

__version__ = "0.1.0"
__all__ = ["GopiInputError", "Camera", "Pose", "SceneObservation", "FurnitureView", "FurniturePrior", "Placement",
           "Candidate", "Case", "Reference", "load_case", "save_case", "load_reference", "wrap_angle", "place",
           "place_case", "Placer", "PlacerConfig"]

_LAZY = {"place", "place_case", "Placer", "PlacerConfig"}


def __getattr__(name):
    if name in _LAZY:
        from . import placer

        return getattr(placer, name)
    raise AttributeError(f"module 'gopi_geo' has no attribute {name!r}")
