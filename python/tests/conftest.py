# Shared fixtures of the Python tests: the project's CLI and source tree
# (set by CTest: DANGERFIELD_CLI, DANGERFIELD_SOURCE_DIR), a local fixed-seed
# generator, and how many random cases to draw (times DANGERFIELD_TEST_SCALE).
import os
import pathlib

import numpy as np
import pytest

SOURCE = pathlib.Path(os.environ.get("DANGERFIELD_SOURCE_DIR", pathlib.Path(__file__).parents[2]))


@pytest.fixture
def cli():
    path = os.environ.get("DANGERFIELD_CLI")
    if not path:
        pytest.fail("DANGERFIELD_CLI is not set: run the tests through ctest")
    return path


@pytest.fixture
def source():
    return SOURCE


@pytest.fixture
def rng():
    return np.random.default_rng(20261217)


def cases(n):
    """n random cases, times $DANGERFIELD_TEST_SCALE (at least 1)."""
    return max(1, int(n * float(os.environ.get("DANGERFIELD_TEST_SCALE", "1"))))
