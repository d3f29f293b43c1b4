"""The prop library: one builder per object family, instances as data.

Each family module defines a frozen ``*Shape`` dataclass (the parameters that make an
instance), builders ``name, xy_m, yaw_rad, shape -> BodySpec`` (the scene element of an
instance standing or lying on the table) and instance catalogues as
:class:`~vlbc.runtime.sim.props.variants.Variants` (the demo instance and the novel, OOD
ones, each with what differs from the demo's). Tasks declare which family and which
catalogue each of their objects uses (:mod:`vlbc.runtime.sim.tasks.declaration`).

- :mod:`~vlbc.runtime.sim.props.variants`: the catalogue type;
- :mod:`~vlbc.runtime.sim.props.shells`: hollow primitives (rings of wall boxes, slab cones);
- :mod:`~vlbc.runtime.sim.props.containers`: bottles, mugs, cups (open hollow cylinders);
- :mod:`~vlbc.runtime.sim.props.particles`: "water" spheres packed in a container;
- :mod:`~vlbc.runtime.sim.props.pens`: pens and pen caps;
- :mod:`~vlbc.runtime.sim.props.spoons`: spoons and shovels lying flat;
- :mod:`~vlbc.runtime.sim.props.pumps`: pump bottles with a sprung head;
- :mod:`~vlbc.runtime.sim.props.boxes`: boxes with two carrying handles;
- :mod:`~vlbc.runtime.sim.props.threaded`: bottles with a screw cap on a thread;
- :mod:`~vlbc.runtime.sim.props.funnel`: funnels, their holder and the bottle they stand on;
- :mod:`~vlbc.runtime.sim.props.scoop` / :mod:`~vlbc.runtime.sim.props.bowls`: the scoop spoon, bowls;
- :mod:`~vlbc.runtime.sim.props.contents`: what lies inside an open container.
"""
