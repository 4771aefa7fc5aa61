"""Build of the optional C extensions; everything else is in pyproject.toml.

difnav_cli/sim/_ring.c (the sonar ray march and the exact distance transform of the simulator) and
difnav_cli/navigator/_search.c (the planners' grid search). optional=True: without a C compiler the
install still succeeds and the simulator and the planners use their numpy/Python paths (the same
results: the sonar ~100x slower per ring, the search much slower). -ffp-contract=off keeps the
compiler from fusing a multiply and an add, which would change the last bit and break equality with
the numpy path.
"""

import sys

from setuptools import Extension, setup

args = [] if sys.platform == "win32" else ["-O2", "-ffp-contract=off"]
setup(ext_modules=[Extension("difnav_cli.sim._ring", ["difnav_cli/sim/_ring.c"], extra_compile_args=args,
                             optional=True),
                   Extension("difnav_cli.navigator._search", ["difnav_cli/navigator/_search.c"],
                             extra_compile_args=args, optional=True)])
