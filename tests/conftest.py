import os

import pytest

# the compiled-kernel cache off for the suite (its own tests turn it on in a temporary folder): no
# background compiler runs competing with the tests, and no files written to the user's cache
os.environ["HEPSOPT_KERNEL_CACHE"] = "off"

from hepsopt.vehicle import load_vehicle


@pytest.fixture(scope="session")
def vehicle():
    return load_vehicle()
