"""The errata pipeline: the paper as printed (``paper_catalog.toml``), reading its LaTeX, judging each entry
against the derivations, the single edits that correct a typo, and the report."""
