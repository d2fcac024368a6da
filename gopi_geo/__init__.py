"""gopi-geo: where, in 3D, does this piece of furniture go in this photo?

Public API (frames and units: world z up, OpenCV camera, metres, radians).
"""
from .errors import GopiInputError
from .io import Case, Reference, load_case, load_reference, save_case
from .types import Camera, Candidate, FurniturePrior, FurnitureView, Placement, Pose, SceneObservation, wrap_angle

__version__ = "0.1.0"
__all__ = ["GopiInputError", "Camera", "Pose", "SceneObservation", "FurnitureView", "FurniturePrior", "Placement",
           "Candidate", "Case", "Reference", "load_case", "save_case", "load_reference", "wrap_angle"]
