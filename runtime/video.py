"""``vlbc run --video``: the scene camera with the active skill and leaf overlaid."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import py_trees

from vlbc.runtime.sim import Simulation


class VideoRecorder:
    """Collects frames at ``fps`` from the episode loop and writes an MP4.

    Args:
        path: output file.
        camera: camera name.
        fps: frames per second of simulated time.
    """

    def __init__(self, path: Path, camera: str = "scene", fps: float = 10.0) -> None:
        self.path = path
        self.camera = camera
        self.fps = fps
        self._frames: list[np.ndarray] = []
        self._next_s = 0.0

    def __call__(self, sim: Simulation, tree: py_trees.trees.BehaviourTree) -> None:
        """Frame hook for :func:`~vlbc.runtime.episode.run_episode`."""
        if sim.time_s + 1e-9 < self._next_s:
            return
        self._next_s += 1.0 / self.fps
        rgb = np.ascontiguousarray(sim.render_rgb(self.camera)[:, :, ::-1])
        tip = tree.root.tip()
        skill = getattr(getattr(tip, "skill", None), "name", "")
        text = (
            f"t={sim.time_s:5.1f}s  {skill} > {tip.name}"
            if tip
            else f"t={sim.time_s:5.1f}s  {tree.root.status.name}"
        )
        cv2.putText(rgb, text, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
        self._frames.append(rgb)

    def write(self) -> int:
        """Write the MP4; returns the number of frames."""
        if not self._frames:
            return 0
        h, w = self._frames[0].shape[:2]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        writer = cv2.VideoWriter(str(self.path), cv2.VideoWriter.fourcc(*"mp4v"), self.fps, (w, h))
        for frame in self._frames:
            writer.write(frame)
        writer.release()
        return len(self._frames)
