import numpy as np
import pytest


@pytest.fixture(scope="session")
def plant():
    from fdd_harness.plant import Plant

    return Plant()


@pytest.fixture
def seed_seq():
    return np.random.SeedSequence(1234)
