"""Perception: camera observations, grounding, point clouds and object-centric anchors.

Modules: :mod:`.observation` (CameraObservation), :mod:`.grounder` (Grounder protocol, mask
noise), :mod:`.pointcloud` (lifting and projection), :mod:`.anchors` (Alg. 1 / Alg. 2 and
rigid anchors), :mod:`.errors` (ObjectLostError).
"""
