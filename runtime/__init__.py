"""vlbc runtime: perception, kinematics, planning, behaviour-tree leaves and the MuJoCo simulation."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")
