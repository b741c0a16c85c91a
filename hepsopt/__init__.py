"""hepsopt: optimal control, simulation and sizing of series-hybrid electric amphibious vehicles.

Public API (a notebook can call these without the CLI)::

    from hepsopt import load_vehicle, model_options, simulate, replay_paper
"""

from .paper import replay_paper
from .physics.options import ModelOptions, model_options
from .simulate import simulate
from .vehicle import Vehicle, load_vehicle

__all__ = ["ModelOptions", "Vehicle", "load_vehicle", "model_options", "replay_paper", "simulate"]
__version__ = "0.1.0"
