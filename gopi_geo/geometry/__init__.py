"""The geometric core: one small module per concept, plain functions on NumPy arrays.

- ``pointcloud``: back-projection of depth, image-space normals.
- ``planes``: least-squares / RANSAC planes, floor and ceiling (``fit_support_planes``).
- ``walls``: walls (sequential vertical RANSAC) and the room yaw.
- ``bev``: the bird's-eye map of what is observed and the placer's queries of it.
- ``frustum``: the insertion frustum of M and signed distances to it.
- ``octree``: FCL OcTree from NumPy voxel keys (octomap binary encoder).
- ``collision``: furniture collision data, occupancy grid + FCL batch collision, depth free space.
- ``projection``: batched z-buffered projection, visible rectangle, overflow, coverage of M.
- ``scene``: ``analyze_scene`` -> ``SceneGeometry`` (one call per case).
- ``checks``: batch checks of N poses (support, collision, free space, frustum, walls).

Their tolerances live in ``gopi_geo.config`` (``SceneConfig``, ``CheckConfig``, ...).
"""
