"""The GOPI network: (furniture points P_o, environment points P_e, in the current furniture frame) ->
(translation increment t (3,) metres, yaw increment direction u_theta (2,), room axis u_phi (2,)).

- "dual" (GOPI-Dual, the paper's default): two encoders with the same architecture and separate
  weights for P_o and P_e; self-attention per stream; cross-attention with the environment tokens as
  queries and the furniture tokens as keys / values; GeM over the cross-attended environment tokens
  -> two MLP heads (t, u_theta); GeM over the environment tokens -> the room-axis head.
- "single" (GOPI-Single): one encoder on the merged cloud (the one-hot type tells the points apart),
  self-attention, GeM -> the three heads (one stream: no cross-attention).
- "regression": one encoder on the merged cloud, GeM, MLP heads (one forward pass at inference).

Per-point features: xyz (current frame, metres), RGB in [0, 1], the image-feature slot (D channels),
one-hot type (scene / frustum / furniture), the four frustum signed distances (metres, clipped to
+-3 m), in that order. u_theta and u_phi come back unnormalised.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import nn

from gopi_geo.errors import GopiInputError

from .config import GopiConfig
from .encoder import ENCODERS, mlp

DIST_CLIP = 3.0  # m, frustum signed distances are clipped to +-this as features


@dataclass
class State:
    """A batch of B network inputs in the current furniture frame (torch float32 unless said):
    env_xyz (B, Ne, 3), env_rgb (B, Ne, 3) in [0, 1], env_kind (B, Ne) int64 (0 scene, 1 frustum),
    env_img (B, Ne, D); furn_xyz (B, No, 3), furn_rgb (B, No, 3), furn_img (B, No, D); normals
    (B, 4, 3) and centre (B, 3) the frustum's lateral planes in the current frame."""

    env_xyz: torch.Tensor
    env_rgb: torch.Tensor
    env_kind: torch.Tensor
    env_img: torch.Tensor
    furn_xyz: torch.Tensor
    furn_rgb: torch.Tensor
    furn_img: torch.Tensor
    normals: torch.Tensor
    centre: torch.Tensor


def frustum_distances(xyz: torch.Tensor, normals: torch.Tensor, centre: torch.Tensor) -> torch.Tensor:
    """Signed distances (B, N, 4) of points xyz (B, N, 3) to the lateral planes (normals (B, 4, 3)
    outward unit, all through centre (B, 3)); negative inside."""
    return torch.einsum("bnk,bjk->bnj", xyz - centre[:, None], normals)


def point_features(xyz, rgb, kind, img, normals, centre) -> torch.Tensor:
    """(B, N, 13 + D) per-point features (see the module docstring); kind (B, N) int64 in {0, 1, 2}."""
    onehot = nn.functional.one_hot(kind, 3).to(xyz.dtype)
    d = frustum_distances(xyz, normals, centre).clamp(-DIST_CLIP, DIST_CLIP)
    return torch.cat([xyz, rgb, img, onehot, d], -1)


class GeM(nn.Module):
    """Generalised-mean pooling over tokens: (B, M, C) -> (B, C), ``(mean(max(x, eps)^p))^(1/p)``
    with a learned exponent p."""

    def __init__(self, p: float = 3.0, eps: float = 1e-6):
        super().__init__()
        self.p = nn.Parameter(torch.tensor(float(p)))
        self.eps = eps

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p = self.p.clamp(1.0, 8.0)
        return x.clamp(min=self.eps).pow(p).mean(1).pow(1.0 / p)


class CrossBlock(nn.Module):
    """Pre-norm cross-attention (queries q (B, Mq, C), keys / values kv (B, Mk, C)) + feed-forward,
    both residual."""

    def __init__(self, width: int, heads: int):
        super().__init__()
        self.nq, self.nk = nn.LayerNorm(width), nn.LayerNorm(width)
        self.att = nn.MultiheadAttention(width, heads, batch_first=True)
        self.ff = nn.Sequential(nn.LayerNorm(width), nn.Linear(width, 2 * width), nn.GELU(), nn.Linear(2 * width, width))

    def forward(self, q: torch.Tensor, kv: torch.Tensor) -> torch.Tensor:
        k = self.nk(kv)
        q = q + self.att(self.nq(q), k, k, need_weights=False)[0]
        return q + self.ff(q)


def _self_attention(width: int, heads: int) -> nn.Module:
    return nn.TransformerEncoderLayer(width, heads, 2 * width, dropout=0.0, activation="gelu", batch_first=True,
                                      norm_first=True)


class GopiNet(nn.Module):
    """The network of one variant (``cfg.net.arch`` in "dual", "single", "regression");
    ``forward(State) -> {"t": (B, 3), "u_theta": (B, 2), "u_phi": (B, 2)}``."""

    def __init__(self, cfg: GopiConfig, encoder: str = "set"):
        super().__init__()
        n = cfg.net
        if n.arch not in ("dual", "single", "regression"):
            raise GopiInputError("net.arch", f"must be 'dual', 'single' or 'regression', got {n.arch!r}")
        self.cfg = cfg
        c_in = 13 + cfg.inputs.image_dim
        make = ENCODERS[encoder]
        C = n.width
        self.enc_e = make(c_in, n)
        if n.arch == "dual":
            self.enc_o = make(c_in, n)
            self.self_o = _self_attention(C, n.heads)
            self.cross = CrossBlock(C, n.heads)
        if n.arch != "regression":
            self.self_e = _self_attention(C, n.heads)
        self.pool = GeM(n.gem_p)
        self.pool_room = GeM(n.gem_p)
        self.head_t = mlp([C, C, 3], last_act=False)
        self.head_u = mlp([C, C, 2], last_act=False)
        self.head_room = mlp([C, C, 2], last_act=False)

    def forward(self, s: State) -> dict:
        fe = point_features(s.env_xyz, s.env_rgb, s.env_kind, s.env_img, s.normals, s.centre)
        kind_o = torch.full(s.furn_xyz.shape[:2], 2, dtype=torch.long, device=s.furn_xyz.device)
        fo = point_features(s.furn_xyz, s.furn_rgb, kind_o, s.furn_img, s.normals, s.centre)
        arch = self.cfg.net.arch
        if arch == "dual":
            _, he = self.enc_e(s.env_xyz, fe)
            _, ho = self.enc_o(s.furn_xyz, fo)
            he, ho = self.self_e(he), self.self_o(ho)
            room = self.pool_room(he)
            g = self.pool(self.cross(he, ho))
        else:
            _, h = self.enc_e(torch.cat([s.env_xyz, s.furn_xyz], 1), torch.cat([fe, fo], 1))
            if arch == "single":
                h = self.self_e(h)
            g = self.pool(h)
            room = self.pool_room(h)
        return {"t": self.head_t(g), "u_theta": self.head_u(g), "u_phi": self.head_room(room)}


def n_parameters(net: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in net.parameters() if p.requires_grad)
