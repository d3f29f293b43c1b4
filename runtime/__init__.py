"""vlbc runtime: perception, kinematics, planning, behaviour-tree leaves and the MuJoCo simulation."""

import os

from vlbc.compiler.numerics import pin_numeric_kernels

os.environ.setdefault("MUJOCO_GL", "egl")
pin_numeric_kernels()  # before anything imports NumPy: the same kernels on every x86-64 machine
