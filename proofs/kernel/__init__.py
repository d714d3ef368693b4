"""The trusted kernel: symbols, domains, projective constructions, the registry of claims and quantities,
the proof engine and the independent checker. It imports nothing from ``proofs.paper``, ``proofs.errata``
or ``proofs.witnesses``."""
