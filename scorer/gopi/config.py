"""Configuration of the learned-only GOPI (the paper's method), one frozen dataclass per concept, and
the variants as named bundles of them (``VARIANTS``).

Lengths metres, angles radians unless a name ends in ``_deg``.
"""
from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

from gopi_geo.errors import GopiInputError


@dataclass(frozen=True)
class InputConfig:
    """What one case becomes (``gopi.inputs``): point samples cached once per case, subsampled per
    forward pass."""

    scene_voxel: float = 0.04  # m, P_s is averaged on this grid before sampling (even density in space;
    # the paper's 1 cm grid keeps ~30k points a frame, far beyond what 2 CPU cores train on)
    cache_scene: int = 4096  # scene points kept per case in the cache (a random subset of the grid)
    cache_frustum: int = 1024  # frustum boundary points kept per case
    cache_furniture: int = 2048  # furniture points kept per case (of the 1 cm fused cloud)
    n_scene: int = 1024  # scene points per forward pass (random subset of the cached ones)
    n_frustum: int = 256  # frustum boundary points per forward pass (0: no frustum points)
    n_furniture: int = 512  # furniture points per forward pass
    depth_stride: int = 8  # px, the low-resolution depth / mask the frustum loss's visibility uses
    image_dim: int = 0  # per-point image-feature channels (the paper's DINOv2 slot; zeros by default,
    # no image model can be downloaded here: ``inputs.ImageFeatures`` is the interface to plug one in)


@dataclass(frozen=True)
class NetConfig:
    """The network (``gopi.model``): "dual" (two encoders, separate weights), "single" (one encoder on
    the merged cloud), "regression" (one encoder on the merged cloud + GeM + MLP, no attention)."""

    arch: str = "dual"
    width: int = 96  # channels C of the encoder output and of the attention blocks
    stem: int = 32  # channels of the per-point embedding
    centres1: int = 256  # set abstraction 1: farthest-point centres ...
    k1: int = 16  # ... and their nearest neighbours
    centres2: int = 64  # set abstraction 2
    k2: int = 16
    heads: int = 4  # attention heads
    gem_p: float = 3.0  # initial GeM exponent (learned)


@dataclass(frozen=True)
class LossConfig:
    """L = L_t + L_theta + w_fru L_fru + w_z L_z + w_room L_room (``gopi.losses``); a weight of 0
    switches a term off (the Vanilla variant has only L_t + L_theta)."""

    beta: float = 0.05  # m, smooth-L1 transition of the translation loss l_t
    w_fru: float = 1.0  # lambda_fru
    w_z: float = 1.0  # lambda_z
    w_room: float = 0.5  # lambda_room
    margin: float = 0.02  # m, hinge margin m of the frustum violation
    w_vis: float = 1.0  # weight of visible overflow points
    w_invis: float = 0.5  # weight of invisible overflow points at zero coverage of M (times 1 - coverage)
    vis_eps: float = 0.05  # m, z-buffer tolerance of the visibility test (low-resolution depth)
    tau: float = 0.1  # softmin temperature of the room-axis loss


@dataclass(frozen=True)
class PerturbConfig:
    """Training states: "gauss" (the paper: environment perturbed about the reference by dt ~ N(0,
    sigma_t^2 I), dyaw ~ N(0, sigma_yaw^2)) or "init" (the regression baseline's: the state inference
    starts from, the frustum centre with a uniform yaw, so one pass is trained for what it sees)."""

    mode: str = "gauss"
    sigma_t: float = 0.5
    sigma_yaw_deg: float = 60.0


@dataclass(frozen=True)
class TrainConfig:
    """AdamW with a cosine learning-rate decay; batch x accumulation samples per update."""

    lr: float = 1e-3
    weight_decay: float = 0.01
    batch: int = 4  # the paper's batch 4 ...
    accum: int = 2  # ... with 2 accumulation steps
    epochs: int = 30
    warmup_steps: int = 200
    grad_clip: float = 1.0
    checkpoint_every_s: float = 300.0
    seed: int = 0


@dataclass(frozen=True)
class InferConfig:
    """Iterative inference (``gopi.infer``): alpha(tau) = step / (1 + decay tau), beta(tau) = noise *
    noise_decay ** (tau // 10), separately for translation and yaw; stop (noise off) when both
    predicted increments stay below the thresholds for ``stop_count`` steps, then a noise-free final
    phase of ``align_share`` x max_steps steps (also the scheduled last steps) where the room-axis
    alignment is blended in (``raar``)."""

    max_steps: int = 50
    step_t: float = 0.3
    step_yaw: float = 0.3
    decay: float = 0.02
    noise_t: float = 0.01  # m
    noise_yaw: float = 0.02  # rad
    noise_decay: float = 0.8
    stop_t: float = 0.05  # m, predicted translation increment below which a step counts as converged
    stop_yaw: float = 0.05  # rad
    stop_count: int = 3
    iterative: bool = True  # False: one forward pass, the whole predicted update applied (w/o iteration)
    raar: bool = True  # room-axis alignment in refinement
    align_share: float = 0.2


@dataclass(frozen=True)
class GopiConfig:
    """One variant: what it is trained with and how it infers."""

    name: str = "dual"
    inputs: InputConfig = field(default_factory=InputConfig)
    net: NetConfig = field(default_factory=NetConfig)
    loss: LossConfig = field(default_factory=LossConfig)
    perturb: PerturbConfig = field(default_factory=PerturbConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    infer: InferConfig = field(default_factory=InferConfig)

    def to_json(self) -> dict:
        return asdict(self)

    @classmethod
    def from_json(cls, d: dict) -> "GopiConfig":
        try:
            return cls(name=d["name"], inputs=InputConfig(**d["inputs"]), net=NetConfig(**d["net"]),
                       loss=LossConfig(**d["loss"]), perturb=PerturbConfig(**d["perturb"]),
                       train=TrainConfig(**d["train"]), infer=InferConfig(**d["infer"]))
        except (KeyError, TypeError) as e:
            raise GopiInputError("gopi config", f"not a GOPI configuration ({e})") from None


_BASE = GopiConfig()
# the trained variants (a weights file each); the inference ablations reuse "dual"'s weights
VARIANTS: dict[str, GopiConfig] = {
    "dual": _BASE,
    "single": replace(_BASE, name="single", net=replace(_BASE.net, arch="single")),
    "vanilla": replace(_BASE, name="vanilla", inputs=replace(_BASE.inputs, n_frustum=0),
                       loss=replace(_BASE.loss, w_fru=0.0, w_z=0.0, w_room=0.0), infer=replace(_BASE.infer, raar=False)),
    "regression": replace(_BASE, name="regression", net=replace(_BASE.net, arch="regression"),
                          loss=replace(_BASE.loss, w_room=0.0), perturb=replace(_BASE.perturb, mode="init"),
                          infer=replace(_BASE.infer, iterative=False, raar=False)),
    "nofruloss": replace(_BASE, name="nofruloss", loss=replace(_BASE.loss, w_fru=0.0)),
    "nofrupts": replace(_BASE, name="nofrupts", inputs=replace(_BASE.inputs, n_frustum=0)),
    # the polishing stage's refiner: GOPI-Dual fine-tuned (``--init`` the dual weights) on states a
    # geometry-first pose is in, a decimetre and a few degrees off, not the paper's 0.5 m / 60 degrees
    "polish": replace(_BASE, name="polish", perturb=replace(_BASE.perturb, sigma_t=0.1, sigma_yaw_deg=10.0),
                      train=replace(_BASE.train, epochs=4, lr=3e-4, warmup_steps=50)),
}
# the variant whose weights the polishing stage ("geo+scorer+refine") loads
POLISH_VARIANT = "polish"
# registered method name -> (trained variant whose weights it loads, inference switches)
METHODS: dict[str, tuple[str, dict]] = {
    "gopi": ("dual", {}),
    "gopi-single": ("single", {}),
    "vanilla": ("vanilla", {}),
    "regression": ("regression", {}),
    "gopi-noiter": ("dual", {"iterative": False}),
    "gopi-noraar": ("dual", {"raar": False}),
    "gopi-nofruloss": ("nofruloss", {}),
    "gopi-nofrupts": ("nofrupts", {}),
}


def variant_config(name: str) -> GopiConfig:
    """The configuration of the trained variant ``name`` (a key of ``VARIANTS``)."""
    if name not in VARIANTS:
        raise GopiInputError("variant", f"unknown GOPI variant {name!r}; known: {', '.join(VARIANTS)}")
    return VARIANTS[name]


def yaw_sigma(cfg: PerturbConfig) -> float:
    """The yaw perturbation's standard deviation in radians."""
    return math.radians(cfg.sigma_yaw_deg)
