"""Every registered claim: its verdict, and an independent re-check of its certificate."""

from __future__ import annotations

import pytest

from proofs.engine import recheck
from proofs.registry import CLAIMS

IDS = sorted(CLAIMS)


@pytest.mark.parametrize("cid", IDS)
def test_claim_certificate_rechecks(cid):
    c = CLAIMS[cid]
    v = c.run()
    assert v.verdict in ("holds", "fails", "unproven")
    if v.verdict == "unproven":
        pytest.skip(f"{cid}: unproven ({v.certificate.detail})")
    assert recheck(v.certificate, c.domain), f"{cid}: certificate does not re-check"
