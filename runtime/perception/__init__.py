"""Perception: camera observations, grounding, point clouds and object-centric anchors.

Modules: :mod:`.observation` (CameraObservation), :mod:`.grounder` (Grounder protocol, mask
noise), :mod:`.pointcloud` (lifting and projection), :mod:`.stereo` (depth from a stereo
pair), :mod:`.orientation` (Alg. 1 on a mask), :mod:`.birdseye` (top-down footprint of world
points, its yaw and shape), :mod:`.anchors` (centroid and contact-point anchors of rigid
objects), :mod:`.deformable` (Alg. 2 corners and arc-length quantiles), :mod:`.errors`
(ObjectLostError).
"""
