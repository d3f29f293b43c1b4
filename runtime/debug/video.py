"""``vlbc run --video``: the scene camera with the active skill, leaf and perceived anchors overlaid.

The anchors drawn are those the tree's Ground leaves wrote to the blackboard
(``/objects/<name>/anchor``), projected with the camera calibration: what the robot
believes, not where the simulator has the objects.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import py_trees

from vlbc.compiler.errors import OutputFileError
from vlbc.compiler.outputs import check_output_path, commit_partial, partial_path
from vlbc.runtime.debug.trace import project_point_px
from vlbc.runtime.evaluation.episode import EpisodeObserver, EpisodeStart
from vlbc.runtime.perception.anchors import ObjectAnchor
from vlbc.runtime.robot.protocol import CameraCalibration, Robot

ANCHOR_BGR = (0, 220, 255)


class VideoRecorder(EpisodeObserver):
    """An episode observer that collects camera frames at ``fps`` and writes an MP4.

    Frames are the robot's camera images at control samples (before the tree's tick at
    that instant), overlaid with the leaf that last ran and the perceived anchors.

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
        self._tree: py_trees.trees.BehaviourTree | None = None

    def begin(self, start: EpisodeStart) -> None:
        """Remember the tree whose active leaf the frames show."""
        self._tree = start.tree

    def on_sample(self, robot: Robot) -> None:
        """Grab a frame when one is due (at ``fps`` of the robot's clock)."""
        if robot.time_s + 1e-9 < self._next_s or self._tree is None:
            return
        self._next_s += 1.0 / self.fps
        observation = robot.observe(self.camera, with_rgb=True)
        assert observation.rgb is not None
        bgr = np.ascontiguousarray(observation.rgb[:, :, ::-1])
        root = self._tree.root
        tip = root.tip()
        skill = getattr(getattr(tip, "skill", None), "name", "")
        text = (
            f"t={robot.time_s:5.1f}s  {skill} > {tip.name}"
            if tip
            else f"t={robot.time_s:5.1f}s  {root.status.name}"
        )
        self._draw_anchors(bgr, robot.calibration(self.camera))
        cv2.putText(bgr, text, (10, 24), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 2, cv2.LINE_AA)
        self._frames.append(bgr)

    def _draw_anchors(self, bgr: np.ndarray, cam: CameraCalibration) -> None:
        """Draw each perceived object anchor as a ring with its object's name."""
        for name, anchor in perceived_anchors().items():
            u, v = project_point_px(anchor.position_m, cam.K, cam.T_world_cam)
            if not (0 <= u < cam.width and 0 <= v < cam.height):
                continue
            centre = (round(u), round(v))
            cv2.circle(bgr, centre, 7, ANCHOR_BGR, 2, cv2.LINE_AA)
            cv2.drawMarker(bgr, centre, ANCHOR_BGR, cv2.MARKER_CROSS, 6, 1, cv2.LINE_AA)
            cv2.putText(
                bgr,
                name,
                (centre[0] + 10, centre[1] - 8),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.5,
                ANCHOR_BGR,
                1,
                cv2.LINE_AA,
            )

    def write(self) -> int:
        """Write the MP4 atomically (a temporary file renamed over the path); returns the number of frames.

        Raises:
            OutputFileError: the file cannot be written.
        """
        if not self._frames:
            return 0
        h, w = self._frames[0].shape[:2]
        check_output_path(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = partial_path(self.path)
        writer = cv2.VideoWriter(str(tmp), cv2.VideoWriter.fourcc(*"mp4v"), self.fps, (w, h))
        if not writer.isOpened():
            raise OutputFileError(str(self.path), "the video writer cannot open it (use an .mp4 name)")
        for frame in self._frames:
            writer.write(frame)
        writer.release()
        commit_partial(self.path)
        return len(self._frames)


def perceived_anchors() -> dict[str, ObjectAnchor]:
    """The anchors the tree has perceived so far, by object (from the blackboard)."""
    anchors = {}
    for key, value in py_trees.blackboard.Blackboard.storage.items():
        parts = key.strip("/").split("/")
        if (
            len(parts) == 3
            and parts[0] == "objects"
            and parts[2] == "anchor"
            and isinstance(value, ObjectAnchor)
        ):
            anchors[parts[1]] = value
    return anchors
