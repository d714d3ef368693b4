"""``python -m proofs.witnesses.calibration``: the table of the synthetic Fig. 10 demonstration."""

from .synthetic import demo_table

demo_table()
