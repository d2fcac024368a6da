"""The geometric core: one small module per concept, plain functions on NumPy arrays.

- ``voxel``: voxel-grid downsampling.
- ``pointcloud``: back-projection of depth, image-space normals.
- ``planes``: least-squares / RANSAC planes, floor and ceiling (``fit_support_planes``).
- ``walls``: walls (sequential vertical RANSAC), room yaw, BEV wall / free-space map.
- ``frustum``: the insertion frustum of M, signed distances, boundary samples P_f.
- ``octree``: FCL OcTree from NumPy voxel keys (octomap binary encoder).
- ``collision``: furniture collision data, occupancy grid + FCL batch collision, depth free space.
- ``projection``: batched z-buffered projection, visible rectangle, overflow, coverage of M.
- ``scene``: ``analyze_scene`` -> ``SceneGeometry`` (one call per case), ``GeometryConfig``.
- ``checks``: batch checks of N poses (collision, free space, support, frustum, walls).
"""
