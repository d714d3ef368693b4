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


def _num(x: float) -> str:
    """A figure of the summary: 0, 2.65, 69.3, 150, 4.3e10."""
    if x < 100:
        return f"{x:.3g}"
    if x < 1e4:
        return f"{x:.0f}"
    mantissa, _, exponent = f"{x:.2g}".partition("e")
    return f"{mantissa}e{int(exponent)}" if exponent else mantissa


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """The worst ULP of every generated function, when the accuracy tests ran, beside the bound it is held to.

    The bound is scaled by the condition number kappa of the point (bound_well + slope kappa ulp: no
    evaluation in doubles does better than about kappa ulp), so a large figure at a large kappa is within
    its bound, not a bug: "4.3e10 ulp at kappa 2.5e10 (bound 4 + 2 kappa = 5e10)".
    """
    accuracy = sys.modules.get("test_generated_accuracy")
    if accuracy is None or not accuracy.WORST_ULP:
        return
    terminalreporter.write_sep("-", "generated code accuracy")
    worst = getattr(accuracy, "WORST_POINT", None)
    if not worst:
        for line in accuracy.worst_ulp_table():
            terminalreporter.write_line(line)
        return
    terminalreporter.write_line(
        f"worst error per function, at its condition number kappa, and the bound it must stay below "
        f"(bound_well + slope kappa ulp); then the worst where kappa <= {accuracy.KAPPA_WELL:g}:"
    )
    for name, by_impl in worst.items():
        for impl, w in by_impl.items():
            bound = w["bound_well"] + w["slope"] * w["kappa"]
            terminalreporter.write_line(
                f"  {name:<32} {impl:<6} {_num(w['ulp']):>8} ulp at kappa {_num(w['kappa']):<8} "
                f"(bound {_num(w['bound_well'])} + {_num(w['slope'])} kappa = {_num(bound)}); "
                f"well conditioned: {_num(w['well'])} ulp (bound {_num(w['bound_well'])})"
            )
