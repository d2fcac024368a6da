"""Point encoders behind one interface: ``PointEncoder.forward(xyz (B, N, 3), feats (B, N, C_in)) ->
(xyz (B, M, 3), feats (B, M, C))``, M downsampled points with C channels.

The paper uses Point Transformer V3, which needs sparse-convolution and GPU kernels. ``SetEncoder``
is a CPU-trainable stand-in keeping what matters at this scale: a per-point embedding, two
PointNet++-style set abstractions (farthest-point centres, k nearest neighbours, shared MLP on
relative positions and features, max-pooling) and a learned positional encoding of the centres. A
PTv3 (or any other) encoder plugs in through ``ENCODERS`` with the same signature.

Everything is invariant to the order of the input points except farthest-point sampling's start
(the first point), and equivariant to rigid motions of the input only through its xyz features
(the network is meant to read absolute positions in the furniture frame).
"""
from __future__ import annotations

from typing import Callable

import torch
from torch import nn

from .config import NetConfig


def farthest_point_sample(xyz: torch.Tensor, m: int) -> torch.Tensor:
    """(B, m) int64 indices of m farthest-point samples of xyz (B, N, 3), starting at point 0
    (deterministic). m >= N returns all indices (then repeats of the last)."""
    B, N, _ = xyz.shape
    if m >= N:
        idx = torch.arange(N, device=xyz.device).expand(B, N)
        return torch.cat([idx, idx[:, -1:].expand(B, m - N)], 1) if m > N else idx
    idx = torch.zeros(B, m, dtype=torch.long, device=xyz.device)
    dist = torch.full((B, N), float("inf"), device=xyz.device)
    far = torch.zeros(B, dtype=torch.long, device=xyz.device)
    ar = torch.arange(B, device=xyz.device)
    with torch.no_grad():
        for i in range(m):
            idx[:, i] = far
            d = ((xyz - xyz[ar, far][:, None]) ** 2).sum(-1)
            dist = torch.minimum(dist, d)
            far = dist.argmax(1)
    return idx


def gather(x: torch.Tensor, idx: torch.Tensor) -> torch.Tensor:
    """x (B, N, C) gathered at idx (B, ...) -> (B, ..., C)."""
    B = x.shape[0]
    flat = idx.reshape(B, -1)
    out = torch.gather(x, 1, flat[..., None].expand(-1, -1, x.shape[-1]))
    return out.reshape(*idx.shape, x.shape[-1])


def mlp(sizes: list[int], last_act: bool = True) -> nn.Sequential:
    """Linear layers with LayerNorm + GELU between them (and after the last when ``last_act``)."""
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(a, b))
        if last_act or i < len(sizes) - 2:
            layers += [nn.LayerNorm(b), nn.GELU()]
    return nn.Sequential(*layers)


class SetAbstraction(nn.Module):
    """Farthest-point centres, their k nearest neighbours, a shared MLP on (relative xyz, features),
    max over the neighbours: (B, N, 3), (B, N, C_in) -> (B, m, 3), (B, m, C_out)."""

    def __init__(self, m: int, k: int, c_in: int, c_out: int):
        super().__init__()
        self.m, self.k = m, k
        self.mlp = mlp([c_in + 3, c_out, c_out])

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor):
        idx = farthest_point_sample(xyz, self.m)
        centres = gather(xyz, idx)
        k = min(self.k, xyz.shape[1])
        with torch.no_grad():
            nn_idx = torch.cdist(centres, xyz).topk(k, dim=-1, largest=False).indices  # (B, m, k)
        rel = gather(xyz, nn_idx) - centres[:, :, None]
        h = self.mlp(torch.cat([rel, gather(feats, nn_idx)], -1))
        return centres, h.max(2).values


class SetEncoder(nn.Module):
    """Embedding -> two set abstractions -> + positional encoding: (B, N, 3), (B, N, C_in) ->
    (B, centres2, 3), (B, centres2, width)."""

    def __init__(self, c_in: int, cfg: NetConfig):
        super().__init__()
        self.embed = mlp([c_in, cfg.stem, cfg.stem])
        c1 = max(cfg.width // 2, 8)
        self.sa1 = SetAbstraction(cfg.centres1, cfg.k1, cfg.stem, c1)
        self.sa2 = SetAbstraction(cfg.centres2, cfg.k2, c1, cfg.width)
        self.pos = nn.Sequential(nn.Linear(3, cfg.width), nn.GELU(), nn.Linear(cfg.width, cfg.width))

    def forward(self, xyz: torch.Tensor, feats: torch.Tensor):
        h = self.embed(feats)
        xyz1, h1 = self.sa1(xyz, h)
        xyz2, h2 = self.sa2(xyz1, h1)
        return xyz2, h2 + self.pos(xyz2)


# encoder name -> constructor (c_in, NetConfig) -> nn.Module with the PointEncoder signature
ENCODERS: dict[str, Callable[[int, NetConfig], nn.Module]] = {"set": SetEncoder}
