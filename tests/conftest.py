import signal

import pytest


@pytest.fixture(autouse=True)
def _signal_handlers_restored():
    """Each test starts with the handlers the session had: the CLI called in-process sets
    SIGINT and SIGTERM handlers of its own (ignored once interrupted), which must not leak
    into the next test."""
    saved = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    yield
    for s, handler in saved.items():
        if handler is not None:  # None: set outside Python, not ours to restore
            signal.signal(s, handler)


@pytest.fixture(scope="session")
def plant():
    """One JSBSim instance for the session (trim resets it between uses)."""
    from fdd_harness.flight.plant import Plant

    return Plant()
