"""Build of the one optional C extension (difnav_cli/sim/_ring.c); everything else is in pyproject.toml.

optional=True: without a C compiler the install still succeeds and the simulator uses its numpy
path (the same readings, ~3x slower per ring). -ffp-contract=off keeps the compiler from fusing a
multiply and an add, which would change the last bit and break equality with the numpy path.
"""

import sys

from setuptools import Extension, setup

args = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off"]
setup(ext_modules=[Extension("difnav_cli.sim._ring", ["difnav_cli/sim/_ring.c"], extra_compile_args=args,
                             optional=True)])
