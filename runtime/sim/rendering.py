"""Offscreen rendering of a MuJoCo model with one OpenGL context for the whole process.

``mujoco.Renderer`` creates an OpenGL context of its own and frees it on close, so every
episode of an evaluation (a fresh model, a fresh renderer) paid for a new context, and the
first upload of a model into a new context (``MjrContext``: shaders, textures, buffers) costs
10-20 times the upload into one that has rendered before: 200-300 ms per episode on a
software rasteriser. :class:`OffscreenRenderer` renders the same images into MuJoCo's
offscreen buffer, in a context that is created once per process and stays current.
``tests/sim/test_rendering.py`` holds its RGB, depth and segmentation images equal to
``mujoco.Renderer``'s, pixel for pixel.
"""

from __future__ import annotations

import mujoco
import numpy as np
from mujoco import gl_context
from numpy.typing import NDArray

_CONTEXT: list[gl_context.GLContext] = []  # the process's context, once created


def shared_context() -> gl_context.GLContext:
    """The process's OpenGL context (created at the first call), made current."""
    if not _CONTEXT:
        _CONTEXT.append(gl_context.GLContext(1, 1))  # surfaceless: the size is not used
    _CONTEXT[0].make_current()
    return _CONTEXT[0]


class OffscreenRenderer:
    """RGB, depth and segmentation images of one model's cameras.

    Args:
        model: the model to render (uploaded to the GPU once, here).
        width: image width in pixels, at most the model's offscreen width.
        height: image height in pixels, at most the model's offscreen height.

    Raises:
        ValueError: the image is larger than the model's offscreen buffer.
    """

    def __init__(self, model: mujoco.MjModel, width: int, height: int) -> None:
        buffer_wh = (int(model.vis.global_.offwidth), int(model.vis.global_.offheight))
        if width > buffer_wh[0] or height > buffer_wh[1]:
            raise ValueError(f"a {width} x {height} image exceeds the model's offscreen buffer {buffer_wh}")
        self._model = model
        self._width, self._height = width, height
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._scene = mujoco.MjvScene(model=model, maxgeom=10000)
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        shared_context()
        self._mjr: mujoco.MjrContext | None = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr)
        self._mjr.readDepthMap = mujoco.mjtDepthMap.mjDEPTH_ZEROFAR

    def rgb(self, data: mujoco.MjData, camera_id: int) -> NDArray[np.uint8]:
        """RGB image (H, W, 3) of a model camera."""
        self._draw(data, camera_id, segmented=False)
        rgb = np.empty((self._height, self._width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._context())
        return np.flipud(rgb).copy()

    def depth_m(self, data: mujoco.MjData, camera_id: int) -> NDArray[np.float32]:
        """Distance (H, W) in metres along the camera axis (z-depth) of each pixel's surface."""
        self._draw(data, camera_id, segmented=True)  # segmented: exact depth far away as well
        buffer = np.empty((self._height, self._width), dtype=np.float32)
        mujoco.mjr_readPixels(None, buffer, self._rect, self._context())
        return np.flipud(self._metric_depth(buffer)).copy()

    def segmentation(self, data: mujoco.MjData, camera_id: int) -> NDArray[np.int32]:
        """Per pixel (H, W, 2): the object id and object type (-1, -1 for the background)."""
        self._draw(data, camera_id, segmented=True)
        rgb = np.empty((self._height, self._width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._context())
        code = rgb.astype(np.uint32) @ np.array([1, 1 << 8, 1 << 16], dtype=np.uint32)  # (H, W) segid + 1
        return np.flipud(self._segment_table()[code]).copy()

    def close(self) -> None:
        """Free the model's GPU resources (the process's context stays)."""
        if self._mjr is not None:
            shared_context()
            self._mjr.free()
            self._mjr = None

    def _context(self) -> mujoco.MjrContext:
        if self._mjr is None:
            raise RuntimeError("the renderer was closed")
        return self._mjr

    def _draw(self, data: mujoco.MjData, camera_id: int, segmented: bool) -> None:
        """Update the scene from ``data`` as seen by a fixed camera and render it offscreen."""
        if not 0 <= camera_id < self._model.ncam:
            raise ValueError(f"camera id {camera_id} is not in [0, {self._model.ncam})")
        context = self._context()
        self._camera.fixedcamid = camera_id
        mujoco.mjv_updateScene(
            self._model, data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, self._scene
        )
        flags = self._scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = segmented
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = segmented
        shared_context()
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, context)  # this model's buffer
        mujoco.mjr_render(self._rect, self._scene, context)
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = False
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = False

    def _metric_depth(self, buffer: NDArray[np.float32]) -> NDArray[np.float32]:
        """Metres (H, W) from the reversed-z depth buffer (1 at the near plane, 0 at the far one).

        The buffer holds ``x = n (f - z) / (z (f - n))`` of a perspective projection with
        clipping planes ``n`` and ``f``, so ``z = f n / ((f - n) x + n)``; the planes' float32
        values are what OpenGL's projection used, and the division is in float64 (as in
        ``mujoco.Renderer``, so that both give the same depth to the last bit).
        """
        extent = self._model.stat.extent
        near = np.float32(self._model.vis.map.znear * extent)
        far = np.float32(self._model.vis.map.zfar * extent)
        c = np.float32(-0.5) * (-(far + near) / (far - near)) - np.float32(0.5)  # = n / (f - n)
        d = np.float32(-0.5) * (-(np.float32(2) * far * near) / (far - near))  # = f n / (f - n)
        return (d / (buffer.astype(np.float64) + c)).astype(np.float32)

    def _segment_table(self) -> NDArray[np.int32]:
        """(object id, object type) (ngeom + 1, 2) of each scene geom by segment id + 1; row 0 background."""
        n = self._scene.ngeom
        table = np.full((n + 1, 2), -1, dtype=np.int32)
        for geom in self._scene.geoms[:n]:
            if geom.segid != -1:
                table[geom.segid + 1] = geom.objid, geom.objtype
        return table


__all__ = ["OffscreenRenderer", "shared_context"]
