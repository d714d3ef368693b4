"""Every registered claim: its verdict, and an independent re-check of its certificate."""

from __future__ import annotations

import pytest

from proofs.kernel.engine import recheck
from proofs.kernel.independent import recheck_verdict
from proofs.kernel.registry import CLAIMS

IDS = sorted(CLAIMS)
#: claims stated so that they fail: the literal reading of a sentence of the paper that is false
EXPECTED_TO_FAIL = {"calibration.affine.unique_modulo_scale_literal"}


@pytest.mark.parametrize("cid", IDS)
def test_claim_verdict_and_certificate(verification, cid):
    r = verification[cid]
    assert r["verdict"] != "error", r["certificate"]["detail"]
    expected = "fails" if cid in EXPECTED_TO_FAIL else "holds"
    assert r["verdict"] == expected, f"{cid}: {r['verdict']}: {r['certificate']['detail']}"
    v = r["_verdict"]
    assert recheck(v.certificate, CLAIMS[cid].domain), f"{cid}: certificate does not re-check"
    independent = recheck_verdict(v)
    assert independent.ok, f"{cid}: the independent checker rejects the certificate: {independent.reason}"
