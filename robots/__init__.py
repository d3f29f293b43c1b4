"""vlbc robots: the robot description files (P1, P2, ALOHA-class) and their loader."""

from vlbc.compiler.numerics import pin_numeric_kernels

pin_numeric_kernels()  # before anything imports NumPy: the same kernels on every x86-64 machine
