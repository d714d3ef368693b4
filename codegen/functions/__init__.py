"""The functions of the generated library, specified from the certified derivations of :mod:`proofs`.

One module per family, each returning a :class:`~codegen.spec.FunctionSpec` per generated function:

* :mod:`.parameters` -- ``sphere_parameters``, ``perspective_parameters`` (Theorem 1), ``dual_parameters``
  (Lemma 3), ``horizon_radius`` (Section 3.1), ``omnidir_parameters``, ``sphere_from_omnidir`` (OpenCV's
  unified model);
* :mod:`.projection` -- ``spherical_projection`` (with its batch fast form) and ``projection_jacobian``
  (Lemma 2, Theorem 1);
* :mod:`.lift` -- ``lift`` (Section 3.1);
* :mod:`.line_images` -- ``line_image_conic``, ``line_image_axes``, ``line_image_foci`` (Section 3.2,
  Lemma 3);
* :mod:`.calibration` -- ``parabolic_calibration`` (Section 5, Eq. (4));
* :mod:`.common` -- what they share: the parameters ``l``, ``m`` and their checks.

Each source expression is taken from :mod:`proofs` (never retyped). The *emitted* expressions are
numerically rewritten forms, each proved equal to its source by :mod:`codegen.verify` before anything is
printed; each module's docstring says which rewriting its functions use, and why.
"""

from __future__ import annotations

import functools

from ..spec import FunctionSpec
from . import calibration, lift, line_images, parameters, projection


@functools.cache
def specs() -> tuple[FunctionSpec, ...]:
    """The specs of the generated library, in output order."""
    return (
        parameters.sphere_parameters(),
        parameters.perspective_parameters(),
        projection.spherical_projection(),
        projection.projection_jacobian(),
        lift.lift(),
        line_images.line_image_conic(),
        line_images.line_image_axes(),
        line_images.line_image_foci(),
        parameters.dual_parameters(),
        parameters.horizon_radius(),
        parameters.omnidir_parameters(),
        parameters.sphere_from_omnidir(),
        calibration.parabolic_calibration(),
    )


def spec(name: str) -> FunctionSpec:
    """The spec of the generated function ``name`` (KeyError if there is none)."""
    return {s.name: s for s in specs()}[name]
