"""Independent numerical witnesses that never use the proofs' algebra: the optical ray trace and the
numeric calibration of Section 5."""
