"""The one compiled part of hepsopt: the KKT solver IPOPT loads (``hepsopt/ocp/kkt_ldl.c``).

Everything else is in pyproject.toml. The extension is optional: without a C compiler the install
goes on and IPOPT uses its MUMPS (``hepsopt.ocp.linear_solver``).
"""

from setuptools import Extension, setup

setup(ext_modules=[Extension("hepsopt.ocp._kkt_ldl", ["hepsopt/ocp/kkt_ldl.c"], optional=True,
                             extra_compile_args=["-O2"])])
