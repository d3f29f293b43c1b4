"""The demo's first frame, perceived as the run perceives its own frames.

The demo anchors and the anchors a run observes are subtracted (Δs, Eq. 7), so they must
come from the same perception: under exact depth, the demo's recorded depth image; under
stereo depth, the same matcher on the demo's recorded stereo pair. Otherwise the matcher's
biases (a footprint fattened on one side, a top read from a height percentile) would show up
as a state change of every object.
"""

from __future__ import annotations

from vlbc.compiler.demo import DemoObservation
from vlbc.compiler.errors import VlbcError
from vlbc.runtime.perception.observation import CameraObservation
from vlbc.runtime.perception.stereo import StereoMatcher, StereoParams, StereoRig


class DemoStereoError(VlbcError):
    """A run with stereo depth needs the demo's stereo pair, and the demo has none.

    Args:
        demo_path: the demo file.
    """

    def __init__(self, demo_path: str) -> None:
        self.demo_path = demo_path
        super().__init__(
            f"{demo_path}: the demo has no stereo pair image (frame0_right_rgb), so realistic "
            "perception cannot perceive its first frame as it perceives the run's; record the demo "
            "again (`vlbc demo record <task>`) or run with --perception oracle"
        )


def demo_observation(
    frame0: DemoObservation, stereo: StereoParams | None, demo_path: str = "<demo>"
) -> CameraObservation:
    """The demo's first frame as a camera observation.

    Args:
        frame0: the demo's first frame.
        stereo: the run's stereo matching parameters; None for exact depth (the recorded
            depth image is used).
        demo_path: the demo file, for the error message.

    Raises:
        DemoStereoError: ``stereo`` is set and the demo has no stereo pair.
    """
    if stereo is None:
        return CameraObservation(
            depth_m=frame0.depth_m, K=frame0.K, T_world_cam=frame0.T_world_cam, time_s=0.0
        )
    if frame0.right_rgb is None or frame0.stereo_baseline_m is None:
        raise DemoStereoError(demo_path)
    matcher = StereoMatcher(StereoRig(K=frame0.K, baseline_m=frame0.stereo_baseline_m), stereo)
    return CameraObservation(
        depth_m=matcher.depth_m(frame0.rgb, frame0.right_rgb),
        K=frame0.K,
        T_world_cam=frame0.T_world_cam,
        time_s=0.0,
        stereo_errors=matcher.depth_errors,
    )
