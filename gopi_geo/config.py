"""Every tolerance and default of gopi-geo, in one place (the model is trimesh's ``tol``).

One frozen dataclass per pipeline stage; each field says its unit and why it has its value.
Functions take the stage's configuration as an argument whose default is the dataclass built
here, so a default exists exactly once. ``PlacerConfig`` composes the stages' configurations:
``PlacerConfig(candidates=CandidateConfig(n_checked=64))`` changes one thing and nothing else.

Lengths are metres, angles radians unless a name ends in ``_deg``, image sizes pixels.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


# ----------------------------------------------------------------------------- resource bounds
MAX_DEPTH_M = 15.0  # m, the maximum indoor range: farther depth readings are no reading (beyond any
# indoor room and any listed sensor's range); the one source for the case reader, the scene and the importers


@dataclass(frozen=True)
class ResourceBudget:
    """What one case may cost in ``gopi-geo place`` whatever its depth values (checked by
    bench/perf_worst_inputs.py; every grid of the scene analysis is sized by the working volume below,
    never by the data's bounding box)."""

    max_rss_mb: float = 1500.0  # MB, peak resident memory of the process placing one 1920x1080 case
    max_seconds: float = 10.0  # s, wall time of one 1920x1080 case (process start-up included)


RESOURCE_BUDGET = ResourceBudget()

EXECUTOR_BACKENDS = ("local", "ray")


@dataclass(frozen=True)
class ExecutorConfig:
    """How a batch of independent tasks runs (``gopi_geo.executor``; docs/scaling.md): one case, one
    scene to generate or one (method, case) pair is a task; every failure is that task's outcome."""

    backend: str = "local"  # "local": processes on this machine; "ray": Ray tasks (the [ray] extra)
    workers: int = 1  # local: worker processes (1 = this process); ray: the CPUs of the local instance it starts
    ray_address: str | None = None  # None: start a local Ray instance; "auto" or "HOST:PORT": join a running cluster
    chunk_size: int = 4  # tasks per Ray task: Ray's overhead per task over 4 cases stays under 5 % of a
    # `geo` placement (bench/perf_executor.py); fewer when there are too few tasks to keep every worker busy
    timeout_s: float = 0.0  # s per task before it is stopped (its worker killed), 0 = no limit
    memory_mb: float | None = RESOURCE_BUDGET.max_rss_mb  # MB a task may allocate beyond what its worker held
    # before it (the worker's address-space limit during the task); Ray: also the memory a task declares; None = unbounded
    cpus_per_task: float = 1.0  # ray: the CPUs a task declares
    max_retries: int = 3  # ray: re-runs of a task whose worker was lost (local: a dead worker is the task's record)
    ship_inputs: bool = True  # ray: input folders travel through Ray as bytes (no shared file system needed)
    start_method: str = "spawn"  # local: multiprocessing start method ("fork" shares the parent's registrations)
    in_process: bool | None = None  # local: run the tasks in this process (None: when there is one worker)
    tasks_per_worker: int | None = None  # local: a worker is replaced after this many tasks (None = never)
    object_store_mb: float = 256.0  # ray: object store of a local instance it starts (inputs, results, weights)


@dataclass(frozen=True)
class ValidationConfig:
    """Plausibility of the inputs (``gopi_geo.validate``; the table is docs/reliability.md). Beyond an
    *error* bound the input is refused (GopiInputError naming the field); beyond a *warning* bound the
    placement is made but comes back with the warning in ``Placement.warnings`` and feasible=False.
    The benchmark's cases and real captures are far inside every bound (roll within 2 degrees, FOV
    43-75 degrees, at least 67 % valid depth outside M, furniture 0.5-2.3 m)."""

    max_depth_median: float = MAX_DEPTH_M  # m, error: the median positive depth is beyond the indoor range
    # (depth in the wrong unit: millimetres saved as metres, a constant 1 km, noise over the PNG range)
    min_fov_deg: float = 10.0  # error: a field of view narrower than this (focal length >> image size)
    max_fov_deg: float = 160.0  # error: wider than this (a focal length of a few pixels, fy = 1e-9)
    max_focal_ratio: float = 2.0  # error: fx / fy (or fy / fx) beyond this: pixels are about square
    principal_margin: float = 0.0  # share of the image size the principal point may lie outside it (error beyond)
    max_roll_deg: float = 30.0  # warning: the image's up is this far from world +z about the optical axis
    # (a camera rolled 90 degrees or upside down: the pose is likely wrong)
    roll_min_horizontal: float = 0.17  # the roll is measured only when world up is off the optical axis by
    # more than this sine (about 10 degrees): a camera looking straight down has no roll
    min_valid_pixels: int = 500  # error: fewer valid depth pixels outside M than this ...
    min_valid_share: float = 0.01  # ... or than this share of the pixels outside M
    warn_valid_share: float = 0.25  # warning: less valid depth outside M than this share
    max_neighbour_step: float = 0.2  # error: the median relative depth step between horizontally adjacent
    # valid pixels is larger (noise, not a depth map: uniform noise gives ~1; real and benchmark frames <= 0.01)
    min_furniture_points: int = 30  # error: a fused furniture cloud of fewer points (1 cm grid)
    min_furniture_size: float = 0.05  # m, error: the furniture's largest side is shorter than this
    max_furniture_size: float = 6.0  # m, error: a side longer than this does not fit in a room
    max_furniture_height: float = 4.0  # m, error: taller than any room
    category_size_factor: float = 2.0  # warning: the largest side is outside the category's typical
    # range (categories.TYPICAL_SIZE) widened by this factor either way
    max_view_extent_ratio: float = 2.0  # warning: a view's points span this many times more (or less)
    # than the median of the views (a view inconsistent with the others)

# ----------------------------------------------------------------------------- loading
FUSION_VOXEL = 0.01  # m, grid of the furniture prior's fused points (the paper's 1 cm)
EXPORT_VOXEL = 0.02  # m, grid of the scene points written to a GLB (as the placer keeps them)


# ----------------------------------------------------------------------------- scene analysis
@dataclass(frozen=True)
class SupportConfig:
    """Floor and ceiling from the point heights (``geometry.planes.fit_support_planes``)."""

    threshold: float = 0.03  # m, plane inlier distance: about 3 sigma of Kinect-class noise at 2-3 m
    min_inliers: int = 100  # points a plane needs at least (in the analysed subset of ~6,000)
    min_inlier_frac: float = 0.01  # ... and this share of the points below / above the camera
    camera_band: float = 0.1  # m, points this close to the camera height are neither floor nor ceiling
    bin_size: float = 0.01  # m, spacing of the height hypotheses of the 1-D consensus
    prominence: float = 2.0  # a plane has this many times the inliers 3 thresholds above and below it
    lowest_percentile: float = 1.0  # % of the heights below the camera taken as floor when no plane is found
    highest_percentile: float = 99.0  # % of the heights above the camera taken as ceiling when no plane is found
    min_points_fallback: int = 10  # points needed for the percentile fallbacks
    below_gap: float = 0.1  # m: points this far below a plane are evidence of a floor under it ...
    below_share: float = 0.005  # ... when at least this share of the points below the camera (and
    # min_points_below) lie there: that plane is a furniture top, the floor is lower (a sliver of it)
    min_points_below: int = 30
    min_camera_height: float = 0.6  # m: a plane nearer than this below the camera is a furniture top (handheld
    # and tripod cameras stand higher); with nothing lower seen, the floor falls back to the camera height
    default_camera_height: float = 1.4  # m, floor below the camera when nothing below is seen (handheld height)
    default_room_height: float = 2.6  # m, ceiling above the floor when none is seen (a typical room)
    min_room_height: float = 2.0  # m, a ceiling lower than this above the floor is furniture, not a ceiling
    min_ceiling_clearance: float = 0.3  # m, the default ceiling is at least this far above the camera


@dataclass(frozen=True)
class WallConfig:
    """Walls by sequential vertical RANSAC and the room yaw (``geometry.walls``)."""

    threshold: float = 0.03  # m, wall inlier distance (same noise model as the floor)
    min_inliers: int = 100  # points a wall needs at least
    min_inlier_frac: float = 0.02  # ... and this share of the non-floor, non-ceiling points
    max_rounds: int = 8  # RANSAC rounds: more walls than this are never seen in one frame
    max_behind_frac: float = 0.02  # share of all points allowed behind a wall (a cabinet face has the wall behind)
    opening_depth: float = 0.5  # m: points this far behind a plane, seen through its inliers' box, are seen
    # through a doorway of a wall (they do not count as behind it); furniture is shallower than this
    min_span: float = 0.8  # m, vertical extent a wall's inliers must reach (furniture faces are lower)
    max_tilt_deg: float = 10.0  # degrees a wall may lean off vertical (gravity is known to about 2 degrees)
    n_hyp: int = 128  # RANSAC hypotheses per round
    n_score: int = 2000  # points each hypothesis is scored on
    shell: float = 2.0  # thresholds around a found wall removed before the next round (its noisy fringe)
    parallel_deg: float = 5.0  # degrees: a plane this parallel to a kept wall ...
    parallel_dist: float = 0.15  # m ... and this close to it is that wall's fringe, not a new wall
    extent_margin: float = 0.3  # m, a wall acts this far beyond the ends of its observed inliers
    agree_deg: float = 3.0  # degrees, room-yaw hypotheses agreeing within this (modulo 90) vote together
    max_normal_z: float = 0.3  # |n_z| of a point normal counted in the room-axis vote (near-vertical surfaces)
    yaw_bins: int = 180  # bins of the room-axis histogram over 90 degrees (0.5 degree each)


@dataclass(frozen=True)
class FrustumConfig:
    """The insertion frustum's near and far depth from the depth around M (``geometry.frustum``)."""

    ring_px: int = 8  # px, ring around M's rectangle whose depth bounds the frustum (also >= 10% of M's side)
    ring_frac: float = 0.1  # share of M's larger side used as ring width when that is wider than ring_px
    margin: float = 0.3  # m added beyond the ring's 5th / 95th depth percentiles (furniture sticks out)
    near_min: float = 0.2  # m, nothing is placed nearer to the camera than this
    min_length: float = 1.0  # m, the frustum is at least this deep
    default_length: float = 5.0  # m, depth range searched when the ring has no valid depth
    min_ring_pixels: int = 10  # valid ring pixels needed to trust the ring's percentiles


@dataclass(frozen=True)
class LevelConfig:
    """Refining the reported gravity (``geometry.level``): capture apps report it a degree or two off,
    which tilts a 3 m floor by 5-10 cm, more than the support and plane tolerances."""

    search_deg: float = 3.0  # the up direction is searched within this of the reported one
    coarse_step_deg: float = 0.5  # first grid of directions (rings this far apart)
    fine_step_deg: float = 0.125  # second grid, around the best of the first
    coarse_bin: float = 0.02  # m, height bins scored on the first grid
    fine_bin: float = 0.01  # m, and on the second
    n_points: int = 2000  # analysed points used (about a 0.3 degree median error on the hard preset)
    min_correction_deg: float = 0.6  # below this the reported gravity is kept: the estimate's own error
    min_gain: float = 0.05  # the levelled heights must be this much flatter than the reported ones (else kept)
    max_correction_deg: float = 2.5  # an estimate this far off is more likely a slope than an app's error: kept


@dataclass(frozen=True)
class GravityConfig:
    """``geometry.gravity.estimate_gravity`` (``gopi-geo import`` without a pose): up direction from the largest up-facing plane, height from the floor."""

    max_tilt_deg: float = 60.0  # degrees world up may lean off the image's up (pitch / roll within +-60)
    n_points: int = 20000  # valid pixels analysed (a seeded uniform subset: enough for a few-cm plane)
    normal_step_deg: float = 0.45  # central-difference step of the pixel normals as a view angle: 4 px at
    # f = 525 px (averages Kinect noise), at least 1 px, and wider than the blocks of an upsampled depth
    max_jump: float = 0.05  # relative depth step that marks a depth edge (no normal there)
    threshold: float = 0.03  # m, plane inlier distance: ~3 sigma of Kinect-class noise at 2-3 m
    n_hyp: int = 512  # RANSAC hypotheses (vectorised, scored at once)
    n_score: int = 4000  # points each hypothesis is scored on
    min_plane_points: int = 200  # up-facing points (of n_points) a plane or a normal cluster needs
    refine_agree_deg: float = 5.0  # the floor's own fit replaces the up when it agrees within this
    support: SupportConfig = field(default_factory=SupportConfig)  # floor consensus along the found up


@dataclass(frozen=True)
class SceneConfig:
    """``geometry.scene.analyze_scene``: points, structure, occupancy, BEV map, frustum."""

    voxel_size: float | None = 0.02  # m, grid of the kept scene points P_s (None: every pixel); 2 cm is
    # below the checks' 3 cm tolerances and keeps P_s small
    pixel_stride: int | None = None  # analyse every k-th pixel; None: about target_columns columns
    target_columns: int = 320  # columns analysed whatever the resolution (stride 2 at 640, 6 at 1920)
    n_analysis: int = 6000  # random valid pixels for the plane / wall / axis fits (enough for 1 degree)
    normal_step: int = 3  # px, finite-difference step of the pixel normals
    normal_max_jump: float = 0.1  # relative depth jump across the step above which it is a depth edge: no normal
    structure_tol: float = 0.05  # m, a point this close to floor, ceiling or a wall (or beyond) is structure
    collision_res: float = 0.03  # m, obstacle voxel edge (keep <= FurnitureConfig.contact_tol)
    bev_cell: float = 0.05  # m, cell of the bird's-eye map
    bev_margin: float = 0.5  # m, the bird's-eye map extends this far beyond the points
    build_fcl: bool = True  # build the FCL OcTree of the obstacles (the exact collision test)
    working_half_size: float = 2.0 * MAX_DEPTH_M  # m, the working volume: scene points farther than this
    # from the camera centre along any world axis are dropped (depth is at most MAX_DEPTH_M, so only
    # nonsense intrinsics put points there); it bounds every grid below whatever the depth values
    max_dense_cells: int = 1 << 25  # occupancy voxels of a dense grid at most (32 MB of bool); a larger
    # obstacle bounding box is stored sparse (sorted voxel keys) with a coarser summed-volume table
    level: LevelConfig = field(default_factory=LevelConfig)
    support: SupportConfig = field(default_factory=SupportConfig)
    walls: WallConfig = field(default_factory=WallConfig)
    frustum: FrustumConfig = field(default_factory=FrustumConfig)


# ----------------------------------------------------------------------------- furniture and checks
@dataclass(frozen=True)
class FurnitureConfig:
    """``geometry.collision.prepare_furniture``: the furniture's collision data."""

    contact_tol: float = 0.03  # m, the furniture is shrunk by this per face: touching is not colliding
    sample_spacing: float = 0.05  # m, grid of the furniture sample points used by every check
    footprint_n: int = 7  # footprint samples per side for the wall check (7 x 7)
    use_mesh: bool = True  # the BVH is the mesh when there is one (else the convex hull of the points)


@dataclass(frozen=True)
class CheckConfig:
    """The feasibility checks (``geometry.checks``)."""

    support_tol: float = 0.03  # m, |bottom - floor| (or |top - ceiling|) allowed for support
    wall_tol: float = 0.05  # m, penetration behind a wall allowed at wall_percentile of the footprint
    wall_percentile: float = 95.0  # % of the footprint samples that must respect wall_tol (noise at the edge)
    free_margin: float = 0.05  # m, a point this far behind the observed depth is hidden (depth noise)
    max_hidden: float = 0.5  # share of points allowed behind observed depth (legitimate occlusion)
    max_behind_structure: float = 0.02  # share allowed behind a wall / floor / ceiling pixel (impossible space)
    zbuffer_eps: float = 0.03  # m, a point is visible where the scene is not nearer by more than this
    max_overflow: float = 0.1  # the paper's frustum ratio r = |R \ M| / |R|; 0.1 is ours (the medium metric preset)
    coverage_cell: int = 8  # px, block size of the mask-coverage measure (sparse points leave holes)


# ----------------------------------------------------------------------------- placer stages
@dataclass(frozen=True)
class MaskPrior:
    """How users draw M around the object's visible rectangle R (gaps: M's side minus R's, in pixels,
    left/top/right/bottom). ``placer.fit`` scores a pose by the likelihood of M's gaps under a careful
    and a quick way of drawing (their mixture under ``CandidateConfig.mask = "auto"``, ``weight`` of
    the quick one).

    Careful: each gap is pad * R's extent + px, pad ~ N(tight_mean, tight_sd), independently per side.
    Quick: each gap is pad * extent with pads of a few % too tight to 40 % loose, but the sides of one
    box tend to be loose alike: per axis, the *difference* of two opposite gaps is N(0,
    rough_centre_sd) x extent (M is centred on the object) and their *sum* is N(rough_sum_mean,
    rough_sum_sd) x extent for a typical quick box, or anything in rough_sum_range x extent (flat,
    Gaussian shoulders of rough_edge) with probability rough_any. So M's centre says where a loosely
    masked object is and its size only refines that: a very loose M costs little. A side whose
    opposite is on the image border has only its own gap (half the sum's densities)."""

    tight_mean: float = 0.05  # a mask drawn carefully: a few % of margin per side ...
    tight_sd: float = 0.02
    tight_px: float = 1.0  # ... plus a pixel
    rough_centre_sd: float = 0.13  # sd of (opposite gaps' difference) / extent: two pads U(0, 0.3) give 0.12
    rough_sum_mean: float = 0.28  # a typical quick box: about 14 % a side ...
    rough_sum_sd: float = 0.14
    rough_sum_range: tuple = (-0.1, 0.9)  # ... but anything from cutting in 5 % a side to 45 % loose ...
    rough_any: float = 0.5  # ... with this probability (0.3 and 0.5 are level on both val splits; 0.5 keeps a 40 % M right)
    rough_edge: float = 0.04  # sd of the shoulders of the flat range, share of the extent
    sd_px: float = 1.5  # px of spread whatever the extent (the fit points' own rectangle is a pixel short)
    weight: float = 0.5  # prior share of quick masks under mask="auto"


MASK_MODES = ("iou", "tight", "rough", "auto")  # the ways of reading M (CandidateConfig.mask)


@dataclass(frozen=True)
class CandidateConfig:
    """``placer.candidates``: coarse grid, projection fit, refinement, the checked subset."""

    coarse_spacing: float = 0.12  # m, translation grid over the frustum's support region
    max_translations: int = 300  # coarse translations at most (the spacing grows beyond)
    min_translations_per_slab: int = 16  # ... but at least this many per ceiling-height slab
    n_between_yaws: int = 1  # directions between neighbouring room axes (1: the diagonals)
    n_fit_points: int = 160  # furniture points projected for the fit to M (hull vertices first)
    n_refine: int = 2  # best coarse poses refined per coarse yaw direction
    seed_min_dist_factor: float = 1.5  # refined seeds are this many coarse_spacing apart ...
    seed_min_yaw_deg: float = 20.0  # ... or this many degrees
    refine_rounds: int = 2  # local-grid rounds, the step halving each round
    refine_step: float = 0.04  # m, first local-grid step
    refine_n: int = 2  # local grid of (2n + 1)^2 translations
    refine_yaw_step: float = float(np.radians(4.0))  # rad, local yaw step
    refine_n_yaw: int = 1  # 2n + 1 local yaws
    seat_bearing_yaws: bool = True  # seats also try the yaw facing the nearest furniture seen
    # wall-backed furniture also tries the inward normals of seen walls off the room axes (a slanted
    # or chamfered wall): its own coarse direction, with its own share of refined seeds and checks
    wall_yaw_walls: int = 2  # at most this many such walls, the largest first (0: off)
    wall_yaw_min_deg: float = 8.0  # degrees a wall's direction must be off the room axes (mod 90)
    axis_snap: float = float(np.radians(5.0))  # rad, yaws this close to a room axis are set onto it (0: off)
    n_checked: int = 96  # candidates given the full checks (an equal share per coarse yaw direction)
    dedupe_cell: float = 0.02  # m, one checked candidate per cell ...
    dedupe_yaw_deg: float = 2.0  # ... and per this many degrees of yaw
    mask: str = "auto"  # how M is read: the mask prior, "tight", "rough" or "auto" (unknown: their
    # mixture, the default), or "iou" (the first wave's rule: IoU with the rectangle a careful user would
    # draw). Chosen on the val splits of both presets (docs/robustness.md)
    mask_prior: MaskPrior = field(default_factory=MaskPrior)
    behind_structure_penalty: float = 50.0  # log-likelihood taken off poses behind walls / floor / ceiling
    iou_share: float = 0.5  # share of the checked candidates taken by the careful-user IoU (mask != "iou")
    mask_padding: float = 0.05  # share of the object's extent in the tight mask's margin, for the fit_iou descriptor
    mask_padding_px: float = 1.0  # px added to that margin per side
    min_ceiling_height: float = 2.2  # m above the floor: lowest ceiling tried when it is not seen
    max_ceiling_height: float = 3.6  # m above the floor: highest one tried
    ceiling_step: float = 0.1  # m between ceiling heights tried
    ceiling_camera_clearance: float = 0.2  # m, an unseen ceiling is at least this far above the camera
    fit_chunk: int = 1024  # poses projected per batch (bounds the (chunk, points) arrays)
    wall_push: float = 0.3  # m: a floor pose cutting a seen wall by up to this moves out of it (0: off)
    wall_gap: float = 0.025  # m left between a moved pose's nearest corner and the wall
    # wall-backed floor furniture: each checked pose facing away from a seen wall also gets a copy
    # moved back along the viewing ray onto that wall, by wall_pull_min to wall_pull metres (0: off;
    # hard val geo+scorer TransAcc 80.3 -> 82.3 with the shipped scorer, 0.5 / 0.8 / 1.2 m level) ...
    wall_pull: float = 0.8
    wall_pull_min: float = 0.05
    # ... to this gap: a seen wall is a few cm off the true one (depth noise, a tilted reported
    # camera), and 2.5 cm put a pulled copy into it on 5 of 300 hard-val cases (0.025 / 0.05 / 0.08:
    # Overall 92.0 / 92.3 / 92.7)
    wall_pull_gap: float = 0.08
    wall_pull_max_deg: float = 30.0  # ... when its front is within this many degrees of the wall's normal


@dataclass(frozen=True)
class HeuristicWeights:
    """Weights of the ``geo`` ranking score (``placer.ranking.heuristic_score``), chosen on val."""

    # chosen on the val splits of both presets (bench/choose_heuristic.py: the smallest mean label
    # distance of the pick over the hard and the f3d-v1 val candidates), with mask_fit_share >= 0.5:
    # below it the careful-user IoU leads and a 40 % M moves the object 0.4 m (the padding
    # test); the unconstrained best (fit 1.5, share 0.25, back_to_wall 1, faces_camera 0.25, axis
    # 0.25) is 2.3 points of TransAcc better on hard val. Was fit 3, back_to_wall 0.6, faces 0.25.
    fit: float = 1.5  # fit to M: (1 - mask_fit_share) * fit_iou + mask_fit_share * mask_fit
    mask_fit_share: float = 0.5  # the mask prior's share of the fit term
    feasible: float = 1.5  # bonus when every check passes
    per_failed_check: float = 0.5  # malus per failed check
    back_to_wall: float = 1.5  # wall-backed categories: exp(-back gap / back_to_wall_scale)
    back_to_wall_scale: float = 0.15  # m, decay of the back-to-wall term
    faces_camera: float = 0.5  # front turned toward the camera (furniture is seen from the front)
    axis: float = 1.0  # cos(4 (yaw - room yaw)): on a room axis
    ahead_free: float = 0.2  # share of free floor in front (non-seats)
    faces_furniture: float = 0.5  # seats: share of blocked floor in front
    furniture_front_back: float = 1.0  # seats: furniture ahead minus furniture behind


@dataclass(frozen=True)
class RankConfig:
    """``placer.ranking``: the result and its distinct alternatives."""

    k: int = 5  # alternatives returned besides the best pose
    alt_min_dist: float = 0.3  # m, alternatives differ by this much in xy (the TransAcc threshold) ...
    alt_min_yaw: float = float(np.radians(30.0))  # rad, ... or by this much in yaw
    weights: HeuristicWeights = field(default_factory=HeuristicWeights)


@dataclass(frozen=True)
class DescriptorConfig:
    """``placer.descriptors``: what the ranking sees of each candidate."""

    max_wall_dist: float = 5.0  # m, wall distance reported where no wall is hit
    min_wall_dist: float = -1.0  # m, penetrations deeper than this are clipped
    ahead: tuple = (0.3, 0.6, 1.0, 1.5)  # m, BEV samples along the front for the free-space profile
    furniture_reach: tuple = (0.3, 0.45, 0.6, 0.8, 1.0)  # m, samples ahead / behind for furniture
    bearing_k: int = 8  # nearest furniture cells averaged for a seat's bearing
    bearing_max_dist: float = 1.2  # m, furniture farther than this is not the seat's table
    bearing_min_dist: float = 0.15  # m, cells nearer than this are the seat's own footprint


@dataclass(frozen=True)
class PlacerConfig:
    """The whole placer: one configuration per stage."""

    scene: SceneConfig = field(default_factory=SceneConfig)
    furniture: FurnitureConfig = field(default_factory=FurnitureConfig)
    candidates: CandidateConfig = field(default_factory=CandidateConfig)
    checks: CheckConfig = field(default_factory=CheckConfig)
    descriptors: DescriptorConfig = field(default_factory=DescriptorConfig)
    ranking: RankConfig = field(default_factory=RankConfig)


__all__ = ["MAX_DEPTH_M", "ResourceBudget", "RESOURCE_BUDGET", "EXECUTOR_BACKENDS", "ExecutorConfig", "ValidationConfig", "FUSION_VOXEL", "EXPORT_VOXEL", "MASK_MODES", "GravityConfig", "LevelConfig", "MaskPrior", "SupportConfig", "WallConfig", "FrustumConfig", "SceneConfig", "FurnitureConfig", "CheckConfig",
           "CandidateConfig", "HeuristicWeights", "RankConfig", "DescriptorConfig", "PlacerConfig"]
