import pytest

from proofs.registry import load_all

load_all()


@pytest.fixture(scope="session")
def registry():
    from proofs.registry import CLAIMS, QUANTITIES

    return CLAIMS, QUANTITIES
