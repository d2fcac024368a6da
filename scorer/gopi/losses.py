"""The GOPI training loss: L = L_t + L_theta + w_fru L_fru + w_z L_z + w_room L_room (the paper's
Eq. for L_ref). Torch, batched over B states; lengths metres, angles radians.

- L_t: smooth-L1 (transition ``beta``) between the predicted translation increment and dt, summed
  over x, y, z; L_z the same on z only (the support term).
- L_theta: cosine loss 1 - <u_theta / |u_theta|, (cos dyaw, sin dyaw)>.
- L_fru: the furniture points moved by the *predicted* update, hinge ``max(0, max_j d_j(x) - m)``
  against the frustum's lateral planes; points with a positive hinge are visible (projected with the
  scene camera in front of the observed depth, or where it is unknown / inside M) or invisible
  (occluded, off-image); each group averaged, visible weighted ``w_vis``, invisible ``w_invis (1 -
  coverage)``, coverage the share of M's low-resolution cells the visible projection covers; an
  empty group adds 0.
- L_room: d_a = 1 - <u_phi / |u_phi|, u_a>^2 for the two room axes a (phi, phi + pi/2),
  ``-tau log(exp(-d_x / tau) + exp(-d_y / tau))``: invariant to swapping the axes and flipping signs.
"""
from __future__ import annotations

from dataclasses import dataclass

import torch
from torch.nn import functional as F

from .config import LossConfig
from .model import frustum_distances


@dataclass
class Targets:
    """What the loss needs besides the network's input: dt (B, 3) metres and dyaw (B,) the true
    forward update; room_yaw (B,) one room axis in the current frame; T_cam_from_cur (B, 4, 4) the
    scene camera from the current frame; K_lr (B, 3, 3) intrinsics of depth_lr (B, h, w) (0 =
    unknown) and mask_lr (B, h, w) bool (M)."""

    dt: torch.Tensor
    dyaw: torch.Tensor
    room_yaw: torch.Tensor
    T_cam_from_cur: torch.Tensor
    K_lr: torch.Tensor
    depth_lr: torch.Tensor
    mask_lr: torch.Tensor


def _unit(u: torch.Tensor) -> torch.Tensor:
    return u / u.norm(dim=-1, keepdim=True).clamp(min=1e-8)


def translation_loss(t: torch.Tensor, dt: torch.Tensor, beta: float) -> torch.Tensor:
    """Mean over the batch of the smooth-L1 translation error summed over the components: t, dt (B, K)."""
    return F.smooth_l1_loss(t, dt, beta=beta, reduction="none").sum(-1).mean()


def yaw_loss(u_theta: torch.Tensor, dyaw: torch.Tensor) -> torch.Tensor:
    """Mean cosine loss 1 - cos(angle between u_theta (B, 2) and the direction of dyaw (B,))."""
    target = torch.stack([torch.cos(dyaw), torch.sin(dyaw)], -1)
    return (1.0 - (_unit(u_theta) * target).sum(-1)).mean()


def room_loss(u_phi: torch.Tensor, room_yaw: torch.Tensor, tau: float) -> torch.Tensor:
    """Mean soft-min room-axis loss of u_phi (B, 2) against the axes room_yaw (B,) and room_yaw + pi/2."""
    u = _unit(u_phi)
    ux = torch.stack([torch.cos(room_yaw), torch.sin(room_yaw)], -1)
    uy = torch.stack([-torch.sin(room_yaw), torch.cos(room_yaw)], -1)
    dx = 1.0 - (u * ux).sum(-1) ** 2
    dy = 1.0 - (u * uy).sum(-1) ** 2
    return (-tau * torch.logsumexp(torch.stack([-dx / tau, -dy / tau], -1), -1)).mean()


def move_points(xyz: torch.Tensor, t: torch.Tensor, u_theta: torch.Tensor) -> torch.Tensor:
    """Object points xyz (B, N, 3) moved by the update (t (B, 3), yaw direction u_theta (B, 2)):
    R(theta) x + t."""
    u = _unit(u_theta)
    c, s = u[:, 0:1], u[:, 1:2]
    x, y, z = xyz[..., 0], xyz[..., 1], xyz[..., 2]
    return torch.stack([c * x - s * y, s * x + c * y, z], -1) + t[:, None]


def frustum_violation(xyz: torch.Tensor, normals: torch.Tensor, centre: torch.Tensor, margin: float) -> torch.Tensor:
    """Hinge ``max(0, max_j d_j(x) - margin)`` (B, N) of points xyz (B, N, 3) against the planes."""
    return F.relu(frustum_distances(xyz, normals, centre).max(-1).values - margin)


@torch.no_grad()
def visibility(xyz: torch.Tensor, tg: Targets, eps: float):
    """Which points xyz (B, N, 3) (current frame) the scene camera sees on the low-resolution depth:
    in the image, in front of the camera, and the depth there unknown, inside M, or not nearer than
    the point by more than ``eps``. Returns (visible (B, N) bool, coverage (B,) share of M's cells
    holding a visible point)."""
    B, N, _ = xyz.shape
    h, w = tg.depth_lr.shape[1:]
    R, tr = tg.T_cam_from_cur[:, :3, :3], tg.T_cam_from_cur[:, :3, 3]
    pc = torch.einsum("bij,bnj->bni", R, xyz) + tr[:, None]
    z = pc[..., 2]
    zs = z.clamp(min=1e-6)
    u = torch.round(tg.K_lr[:, 0:1, 0] * pc[..., 0] / zs + tg.K_lr[:, 0:1, 2])
    v = torch.round(tg.K_lr[:, 1:2, 1] * pc[..., 1] / zs + tg.K_lr[:, 1:2, 2])
    ok = (z > 1e-6) & (u >= 0) & (u < w) & (v >= 0) & (v < h)
    pix = torch.where(ok, v * w + u, torch.zeros_like(u)).long()
    d = torch.gather(tg.depth_lr.reshape(B, -1), 1, pix)
    m = torch.gather(tg.mask_lr.reshape(B, -1), 1, pix)
    vis = ok & ((d <= 0) | m | (z <= d + eps))
    hit = torch.zeros(B, h * w + 1, dtype=torch.bool, device=xyz.device)  # the last cell: every invisible point
    hit.scatter_(1, torch.where(vis, pix, torch.full_like(pix, h * w)), torch.ones_like(vis))
    Mf = tg.mask_lr.reshape(B, -1)
    cov = (hit[:, :-1] & Mf).sum(1) / Mf.sum(1).clamp(min=1)
    return vis, cov.to(xyz.dtype)


def frustum_loss(v: torch.Tensor, visible: torch.Tensor, coverage: torch.Tensor, w_vis: float,
                 w_invis: float) -> torch.Tensor:
    """Mean over the batch of ``w_vis mean(v | visible, v > 0) + w_invis (1 - coverage) mean(v |
    invisible, v > 0)``; v (B, N) hinge values, visible (B, N) bool, coverage (B,); an empty group adds 0."""
    out = v.new_zeros(v.shape[0])
    for group, w in ((visible, w_vis * torch.ones_like(coverage)), (~visible, w_invis * (1.0 - coverage))):
        sel = group & (v > 0)
        n = sel.sum(1)
        mean = (v * sel).sum(1) / n.clamp(min=1)
        out = out + torch.where(n > 0, w * mean, torch.zeros_like(mean))
    return out.mean()


def gopi_loss(out: dict, furn_xyz: torch.Tensor, normals: torch.Tensor, centre: torch.Tensor, tg: Targets,
              cfg: LossConfig) -> dict:
    """Every term and the total (scalars) for network outputs ``out`` (t, u_theta, u_phi) on a
    batch with furniture points furn_xyz (B, N, 3) and frustum planes (normals, centre) in the current
    frame. Terms with weight 0 are not computed (reported as 0)."""
    terms = {"t": translation_loss(out["t"], tg.dt, cfg.beta), "yaw": yaw_loss(out["u_theta"], tg.dyaw)}
    zero = terms["t"].new_zeros(())
    terms["z"] = translation_loss(out["t"][:, 2:], tg.dt[:, 2:], cfg.beta) if cfg.w_z else zero
    terms["room"] = room_loss(out["u_phi"], tg.room_yaw, cfg.tau) if cfg.w_room else zero
    if cfg.w_fru:
        moved = move_points(furn_xyz, out["t"], out["u_theta"])
        v = frustum_violation(moved, normals, centre, cfg.margin)
        vis, cov = visibility(moved.detach(), tg, cfg.vis_eps)
        terms["fru"] = frustum_loss(v, vis, cov, cfg.w_vis, cfg.w_invis)
    else:
        terms["fru"] = zero
    terms["total"] = terms["t"] + terms["yaw"] + cfg.w_fru * terms["fru"] + cfg.w_z * terms["z"] + cfg.w_room * terms["room"]
    return terms
