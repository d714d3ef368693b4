import sys

import pytest

from proofs.kernel.registry import load_all

load_all()


@pytest.fixture(scope="session")
def registry():
    from proofs.kernel.registry import CLAIMS, QUANTITIES

    return CLAIMS, QUANTITIES


@pytest.fixture(scope="session")
def verification():
    """One full verification run (every claim, every catalog entry), shared by the tests that need it."""
    from proofs.errata.report import run_all

    return {r["id"]: r for r in run_all()}


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """The worst ULP of every generated function, when the accuracy tests ran."""
    accuracy = sys.modules.get("test_generated_accuracy")
    if accuracy is not None and accuracy.WORST_ULP:
        terminalreporter.write_sep("-", "generated code accuracy")
        for line in accuracy.worst_ulp_table():
            terminalreporter.write_line(line)
