"""Deprecated: the object builders moved to :mod:`vlbc.runtime.sim.props`."""

from vlbc.runtime.sim.props.containers import bottle, mug
from vlbc.runtime.sim.props.particles import WATER_RGBA, particle_positions, particles
from vlbc.runtime.sim.props.shells import open_cylinder as container_geoms

__all__ = ["WATER_RGBA", "bottle", "container_geoms", "mug", "particle_positions", "particles"]
