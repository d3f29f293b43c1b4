"""vlbc compiler: task specs (YAML and DSL), demos, decomposition into skills and the tree IR."""

from vlbc.compiler.numerics import pin_numeric_kernels

pin_numeric_kernels()  # before anything imports NumPy: the same kernels on every x86-64 machine
