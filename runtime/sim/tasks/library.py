"""Deprecated: the container catalogues moved to :mod:`vlbc.runtime.sim.props.containers`."""

from vlbc.runtime.sim.props.containers import BOTTLES, MUGS, ContainerShape

__all__ = ["BOTTLES", "MUGS", "ContainerShape"]
