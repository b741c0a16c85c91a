import os

import pytest

# the compiled-kernel cache off for the suite (its own tests turn it on in a temporary folder): no
# background compiler runs competing with the tests, and no files written to the user's cache
os.environ["HEPSOPT_KERNEL_CACHE"] = "off"

from hepsopt.vehicle import load_vehicle


@pytest.fixture(scope="session")
def vehicle():
    return load_vehicle()


@pytest.fixture(scope="session")
def consistent_vehicle(vehicle):
    """The packaged vehicle as the consistent model sees it: gears as parts (0.975^2), ITTC sea water at 15 C."""
    from hepsopt.physics.model_vehicle import effective_vehicle
    from hepsopt.physics.options import CONSISTENT

    return effective_vehicle(vehicle, CONSISTENT)
