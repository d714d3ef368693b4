"""The paper's results, one module per result, named so that the listing is the table of contents:
``sec2_...`` (Section 2) to ``sec5_...``, ``sec3p1_`` for Section 3.1, ``sec_a1_`` for Appendix 1, and
``sec_x_`` for what the paper does not contain (the unified camera model of Mei and OpenCV). Importing
this package registers every claim and quantity."""

# isort: skip_file
# (the import order is the registration order of the claims: the report's order)

from . import (  # noqa: F401
    sec_a1_conic_normal_form,
    sec5_calibration,
    sec2_lemma1_parabolic_stereographic,
    sec3_lemma2_sphere_equivalence,
    sec4_lemma3_foci_duality,
    sec4_lemma4_foci_locus,
    sec3p2_line_images,
    sec3_note1_oblique_image_plane,
    sec3p1_point_images,
    sec3_theorem1_projective_equivalence,
    sec4_theorem2_duality,
    sec_x_unified_model,
    sec3p2_degenerate_line_images,
)
