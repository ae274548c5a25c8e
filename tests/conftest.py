import pytest


@pytest.fixture(scope="session")
def plant():
    """One JSBSim instance for the session (trim resets it between uses)."""
    from fdd_harness.flight.plant import Plant

    return Plant()
