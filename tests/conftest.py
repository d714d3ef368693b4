import pytest

from proofs.registry import load_all

load_all()


@pytest.fixture(scope="session")
def registry():
    from proofs.registry import CLAIMS, QUANTITIES

    return CLAIMS, QUANTITIES


@pytest.fixture(scope="session")
def verification():
    """One full verification run (every claim, every catalog entry), shared by the tests that need it."""
    from proofs.report import run_all

    return {r["id"]: r for r in run_all()}
