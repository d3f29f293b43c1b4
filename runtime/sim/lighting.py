"""Scene illumination (``--lighting``): the lights the MJCF is compiled with, seeded per episode.

``normal`` is the scene's fixed lighting (two soft overhead lights without shadows and MuJoCo's
default headlight). The other conditions change the light the cameras see, so the rendered
RGB, and with it the stereo depth matched from it, change for real:

- ``uneven``: one or two spot lights with hard shadows at seeded positions and directions
  over the table, a strong intensity ratio between their pools and the rest of the table,
  a warm or cool colour temperature (an RGB tint from a Kelvin value), and only a weak
  shadowless fill;
- ``dim``: every light and the headlight scaled down by a seeded factor in :data:`DIM_SCALE`,
  and the sensor's read and shot noise added to each frame (:class:`SensorNoise`);
- ``bright``: overexposed: the lights' diffuse scaled up by a seeded factor in
  :data:`BRIGHT_SCALE`, a stronger headlight and strong specular highlights.

Every draw comes from a generator of its own, seeded with the episode seed and
:data:`LIGHTING_STREAM`, so a lighting condition shifts no other draw of the episode (the
placement, the grounder, the injector, the fault).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from vlbc.compiler.errors import VlbcError
from vlbc.runtime.sim.scene import _vec as _xml_vec

LIGHTINGS = ("normal", "uneven", "dim", "bright")
"""The lighting conditions ``--lighting`` accepts (``normal`` is the default)."""
LIGHTING_STREAM = 0x11647
"""The second word of the lighting generator's seed (the first is the episode seed)."""
DIM_SCALE = (0.2, 0.35)
"""Range of the factor a ``dim`` scene scales every light by."""
BRIGHT_SCALE = (1.5, 2.0)
"""Range of the factor a ``bright`` scene scales the lights' diffuse by."""
KELVIN_RANGE = (2700.0, 6500.0)
"""Range of the colour temperature of an ``uneven`` scene's spot lights (warm tungsten to daylight)."""
TABLE_SPOT_HALF_XY_M = (0.35, 0.3)
"""Half extents of the table region the spot lights aim at (the objects' workspace)."""

Vec3 = tuple[float, float, float]


class UnknownLightingError(VlbcError):
    """``--lighting`` named a lighting condition that does not exist."""

    def __init__(self, lighting: str) -> None:
        self.lighting = lighting
        super().__init__(f"unknown lighting '{lighting}'; valid choices: {', '.join(LIGHTINGS)}")


@dataclass(frozen=True)
class Light:
    """One MJCF ``<light>``.

    Attributes:
        pos_m: position in the world frame.
        dir: direction it shines in (the world frame; MuJoCo normalises it).
        diffuse: diffuse RGB.
        castshadow: whether it casts (hard, shadow-mapped) shadows.
        spot: a spot light (cone of ``cutoff_deg``, falloff ``exponent``); False: a
            directional light (parallel rays, no falloff).
        ambient: ambient RGB.
        specular: specular RGB.
        cutoff_deg: the spot's cone half-angle.
        exponent: the spot's angular falloff exponent.
    """

    pos_m: Vec3
    dir: Vec3
    diffuse: Vec3
    castshadow: bool = False
    spot: bool = True
    ambient: Vec3 | None = None
    specular: Vec3 | None = None
    cutoff_deg: float | None = None
    exponent: float | None = None

    def xml(self) -> str:
        """The ``<light>`` element (attributes left at MuJoCo's defaults are not written)."""
        attrs = [
            f'pos="{_xml_vec(self.pos_m)}"',
            f'dir="{_xml_vec(self.dir)}"',
            f'diffuse="{_xml_vec(self.diffuse)}"',
        ]
        if not self.spot:
            attrs.append('type="directional"')
        if self.ambient is not None:
            attrs.append(f'ambient="{_xml_vec(self.ambient)}"')
        if self.specular is not None:
            attrs.append(f'specular="{_xml_vec(self.specular)}"')
        if self.cutoff_deg is not None:
            attrs.append(f'cutoff="{self.cutoff_deg:.6g}"')
        if self.exponent is not None:
            attrs.append(f'exponent="{self.exponent:.6g}"')
        attrs.append(f'castshadow="{"true" if self.castshadow else "false"}"')
        return f"<light {' '.join(attrs)}/>"


@dataclass(frozen=True)
class Headlight:
    """MuJoCo's headlight (a directional light at the camera); the defaults are MuJoCo's."""

    ambient: float = 0.1
    diffuse: float = 0.4
    specular: float = 0.5

    def xml(self) -> str:
        """The ``<headlight>`` element of ``<visual>`` ("" for MuJoCo's default headlight)."""
        if self == Headlight():
            return ""
        a, d, s = (f"{v:.6g} {v:.6g} {v:.6g}" for v in (self.ambient, self.diffuse, self.specular))
        return f'<headlight ambient="{a}" diffuse="{d}" specular="{s}"/>'


@dataclass(frozen=True)
class SensorNoise:
    """A camera's read and shot noise, added to each rendered 8-bit frame.

    The noise of a pixel of value ``v`` (DN) is Gaussian with standard deviation
    ``sqrt(read_dn**2 + v / electrons_per_dn)``: a constant read noise and the photon shot
    noise of the ``v * electrons_per_dn`` electrons collected. Left and right frames get
    independent noise, so it also decorrelates the stereo pair as a real sensor's does.

    Attributes:
        read_dn: read noise in DN.
        electrons_per_dn: the sensor's conversion gain (electrons per DN).
    """

    read_dn: float = 2.0
    electrons_per_dn: float = 4.0

    def apply(self, rgb: NDArray[np.uint8], rng: np.random.Generator) -> NDArray[np.uint8]:
        """``rgb`` (H, W, 3) with one draw of the noise, clipped to [0, 255]."""
        value = rgb.astype(np.float32)
        sigma = np.sqrt(self.read_dn**2 + value / self.electrons_per_dn)  # (H, W, 3) DN
        noisy = value + sigma * rng.standard_normal(rgb.shape, dtype=np.float32)
        return np.asarray(np.clip(np.rint(noisy), 0, 255), dtype=np.uint8)


@dataclass(frozen=True)
class Lighting:
    """One episode's illumination: the scene lights, the headlight and the sensor noise it causes.

    Attributes:
        name: the condition (one of :data:`LIGHTINGS`).
        lights: the scene's lights.
        headlight: MuJoCo's headlight.
        noise: the camera noise visible in this light (None: none, as under ``normal``).
        kelvin: the colour temperature of the lights, where it was drawn.
    """

    name: str
    lights: tuple[Light, ...]
    headlight: Headlight = field(default_factory=Headlight)
    noise: SensorNoise | None = None
    kelvin: float | None = None

    def lights_xml(self) -> str:
        """The ``<light>`` elements of the worldbody, one a line."""
        return "\n".join(light.xml() for light in self.lights)


NORMAL = Lighting(
    "normal",
    (
        Light((0.0, -0.5, 2.0), (0.0, 0.3, -1.0), (0.8, 0.8, 0.8)),
        Light((0.0, 0.8, 2.0), (0.0, -0.3, -1.0), (0.4, 0.4, 0.4)),
    ),
)
"""The scene's fixed lighting (as before ``--lighting`` existed)."""


def lighting_for(name: str, seed: int) -> Lighting:
    """The lighting of condition ``name`` for the episode of ``seed``.

    Raises:
        UnknownLightingError: ``name`` is not one of :data:`LIGHTINGS`.
    """
    if name not in LIGHTINGS:
        raise UnknownLightingError(name)
    if name == "normal":
        return NORMAL
    rng = np.random.default_rng([seed, LIGHTING_STREAM])
    if name == "uneven":
        return _uneven(rng)
    if name == "dim":
        return _dim(rng)
    return _bright(rng)


def noise_rng(seed: int) -> np.random.Generator:
    """The generator of the sensor noise of the episode of ``seed`` (apart from the lights' draws)."""
    return np.random.default_rng([seed, LIGHTING_STREAM, 1])


def kelvin_to_rgb(kelvin: float) -> Vec3:
    """The RGB tint (largest channel 1) of a black body at ``kelvin``.

    Tanner Helland's fit of the CIE 1964 black-body colours, valid from 1000 K to 40000 K.
    """
    t = float(np.clip(kelvin, 1000.0, 40000.0)) / 100.0
    if t <= 66.0:
        r = 255.0
        g = 99.4708025861 * np.log(t) - 161.1195681661
        b = 0.0 if t <= 19.0 else 138.5177312231 * np.log(t - 10.0) - 305.0447927307
    else:
        r = 329.698727446 * (t - 60.0) ** -0.1332047592
        g = 288.1221695283 * (t - 60.0) ** -0.0755148492
        b = 255.0
    rgb = np.clip(np.array([r, g, b]), 0.0, 255.0)
    rgb = rgb / rgb.max()
    return (float(rgb[0]), float(rgb[1]), float(rgb[2]))


def _uneven(rng: np.random.Generator) -> Lighting:
    kelvin = float(rng.uniform(*KELVIN_RANGE))
    tint = np.asarray(kelvin_to_rgb(kelvin))
    spots = tuple(_spot(rng, tint) for _ in range(int(rng.integers(1, 3))))
    fill = float(rng.uniform(0.12, 0.2))
    fill_light = Light((0.0, -0.5, 2.0), (0.0, 0.3, -1.0), _scaled(tint, fill), spot=False)
    return Lighting("uneven", (*spots, fill_light), Headlight(0.05, 0.1, 0.2), kelvin=kelvin)


def _spot(rng: np.random.Generator, tint: NDArray[np.float64]) -> Light:
    """A shadow-casting spot light aimed at a seeded point of the table, from a seeded side."""
    half = np.asarray(TABLE_SPOT_HALF_XY_M)
    target = np.array([*rng.uniform(-half, half), 0.0])  # (3,) on the table top
    azimuth = rng.uniform(0.0, 2.0 * np.pi)
    reach_m, height_m = rng.uniform(0.3, 0.8), rng.uniform(1.0, 1.6)
    pos = target + np.array([reach_m * np.cos(azimuth), reach_m * np.sin(azimuth), height_m])
    direction = (target - pos) / np.linalg.norm(target - pos)
    return Light(
        _vec(pos),
        _vec(direction),
        _scaled(tint, float(rng.uniform(0.9, 1.3))),
        castshadow=True,
        specular=(0.3, 0.3, 0.3),
        cutoff_deg=float(rng.uniform(20.0, 35.0)),
        exponent=float(rng.uniform(5.0, 20.0)),
    )


def _dim(rng: np.random.Generator) -> Lighting:
    scale = float(rng.uniform(*DIM_SCALE))
    lights = tuple(
        Light(light.pos_m, light.dir, _scaled(np.asarray(light.diffuse), scale)) for light in NORMAL.lights
    )
    base = Headlight()
    headlight = Headlight(base.ambient * scale, base.diffuse * scale, base.specular * scale)
    return Lighting("dim", lights, headlight, noise=SensorNoise())


def _bright(rng: np.random.Generator) -> Lighting:
    scale = float(rng.uniform(*BRIGHT_SCALE))
    lights = tuple(
        Light(light.pos_m, light.dir, _scaled(np.asarray(light.diffuse), scale), specular=(0.9, 0.9, 0.9))
        for light in NORMAL.lights
    )
    return Lighting("bright", lights, Headlight(0.3, 0.7, 0.9))


def _scaled(rgb: NDArray[np.float64], factor: float) -> Vec3:
    return _vec(rgb * factor)


def _vec(v: NDArray[np.float64]) -> Vec3:
    return (float(v[0]), float(v[1]), float(v[2]))
