"""gopi-geo: where, in 3D, does this piece of furniture go in this photo?

Public API (frames and units: world z up, OpenCV camera, metres, radians). ``Placer`` imports the
geometry stack lazily on first use.
"""
from .api import place, place_case
from .config import (CandidateConfig, CheckConfig, DescriptorConfig, FrustumConfig, FurnitureConfig, HeuristicWeights,
                     PlacerConfig, RankConfig, SceneConfig, SupportConfig, WallConfig)
from .errors import GopiInputError
from .io import Case, Reference, load_case, load_reference, save_case
from .methods import available_methods, register
from .types import Camera, Candidate, FurniturePrior, FurnitureView, Placement, Pose, SceneObservation, wrap_angle

__version__ = "0.1.0"
__all__ = ["GopiInputError", "Camera", "Pose", "SceneObservation", "FurnitureView", "FurniturePrior", "Placement",
           "Candidate", "Case", "Reference", "load_case", "save_case", "load_reference", "wrap_angle", "place",
           "place_case", "available_methods", "register", "Placer", "PlacerConfig", "SceneConfig", "SupportConfig",
           "WallConfig", "FrustumConfig", "FurnitureConfig", "CheckConfig", "CandidateConfig", "DescriptorConfig",
           "RankConfig", "HeuristicWeights"]


def __getattr__(name):
    if name == "Placer":
        from .placer import Placer

        return Placer
    raise AttributeError(f"module 'gopi_geo' has no attribute {name!r}")
