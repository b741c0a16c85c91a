"""The problem files shipped with hepsopt, installed as the package ``hepsopt.problem_files``.

This folder is also where ``hepsopt solve NAME`` looks first when run from the repository (or from
any folder with a ``problems/`` of its own): a ``problems/NAME.toml`` there wins over a shipped one.
"""
