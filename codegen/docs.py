"""One documentation model per generated function; the C comment and the numpy docstring print it.

:func:`document` gathers, once per function, everything its documentation says, in no language's syntax:
what it computes, its scalar arguments and the conditions on them, its point input, its outputs and
their validity masks, the claims and proofs it rests on and the numerical rationale of its branches
(:class:`FunctionDoc`). The emitters are two printers of it: :func:`codegen.emit_c.doc_comment` (the block
comments of ``cat_f`` and ``cat_f_batch``: pointers, counts, status codes) and
:func:`codegen.emit_numpy.docstring` (Args / Returns / Raises: shapes, masks, ``ValueError``). Neither
reads the spec for its documentation, so the two cannot say different things about a function.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import prod

from .spec import FunctionSpec
from .verify import Evidence


@dataclass(frozen=True)
class ArgumentDoc:
    """A scalar argument (a camera or mirror parameter)."""

    name: str
    doc: str


@dataclass(frozen=True)
class PointsDoc:
    """The per-point input ``name``: ``len(components)`` numbers per point (the last axis in numpy)."""

    name: str
    doc: str
    components: tuple[str, ...]

    @property
    def dim(self) -> int:
        return len(self.components)


@dataclass(frozen=True)
class OutputDoc:
    """An output: ``shape`` per point (``()`` for a scalar, ``(2,)``, ``(3, 3)``), valid where ``mask`` is."""

    name: str
    doc: str
    shape: tuple[int, ...]
    mask: str

    @property
    def size(self) -> int | None:
        """The number of components per point (None: a scalar)."""
        return prod(self.shape) if self.shape else None


@dataclass(frozen=True)
class MaskDoc:
    """A validity mask: says where ``outputs`` are finite and valid. ``returned``: returned by default (in
    numpy; the others are returned on request, see :attr:`FunctionDoc.masks_on_request`)."""

    name: str
    outputs: tuple[str, ...]
    returned: bool = True


@dataclass(frozen=True)
class ClaimDoc:
    """A claim of :mod:`proofs` the function rests on: its id and where the paper states it."""

    id: str
    where: str


@dataclass(frozen=True)
class FitDoc:
    """A function of a whole point set (a least-squares fit): at least ``min_count`` points; ``failure``
    says what data it cannot fit."""

    min_count: int
    failure: str
    #: what every point must satisfy (else invalid input)
    point_checks: tuple[str, ...] = ()
    #: how the tolerances of the validity conditions were chosen
    note: str = ""


@dataclass(frozen=True)
class FunctionDoc:
    """Everything the documentation of one generated function says.

    ``checks``: the conditions valid parameters meet besides being finite; ``point_conditions``: those on
    a point besides being finite (e.g. ``X != 0``); ``strict_point``: a point failing them is an error in
    numpy, not a masked point. ``masks``: in order, the first the primary one (the C status, numpy's
    ``valid``). ``decided_by``: the decision procedure that proved ``proofs``; ``numerics``: why each
    emitted form is written as it is; ``fast``: the batch functions use a fast form where it is accurate.
    """

    name: str
    summary: str
    description: str
    params: tuple[ArgumentDoc, ...]
    checks: tuple[str, ...]
    point: PointsDoc | None
    point_conditions: tuple[str, ...]
    strict_point: bool
    outputs: tuple[OutputDoc, ...]
    masks: tuple[MaskDoc, ...]
    masks_on_request: bool
    fit: FitDoc | None
    claims: tuple[ClaimDoc, ...]
    decided_by: str
    proofs: tuple[str, ...]
    numerics: tuple[str, ...]
    fast: bool

    @property
    def primary(self) -> MaskDoc:
        return self.masks[0]

    def outputs_of(self, mask: str) -> tuple[OutputDoc, ...]:
        return tuple(o for o in self.outputs if o.mask == mask)


def numerics(spec: FunctionSpec) -> tuple[str, ...]:
    """The numerical rationale of every branch that has one, then of the batch fast form."""
    outs = spec.outputs
    notes = [f"{o.name} branch {i + 1}: {b.note}" for o in outs for i, b in enumerate(o.branches) if b.note]
    if spec.fast is not None:
        fo = spec.fast.outputs
        notes += [f"batch fast form, {o.name} branch {i + 1}: {b.note}"
                  for o in fo for i, b in enumerate(o.branches) if b.note]
        if spec.fast.note:
            notes.append(f"batch fast form: {spec.fast.note}")
    return tuple(notes)


def document(spec: FunctionSpec, evidence: Evidence) -> FunctionDoc:
    """The documentation of ``spec``, with the claims and proofs its verification established."""
    pt = spec.point
    returned = set(spec.masks if spec.returned_masks is None else spec.returned_masks)
    red = spec.reduction
    return FunctionDoc(
        name=spec.name,
        summary=spec.summary,
        description=spec.doc,
        params=tuple(ArgumentDoc(p.name, p.doc) for p in spec.params),
        checks=tuple(c.message for c in spec.checks),
        point=None if pt is None else PointsDoc(pt.name, pt.doc, pt.names),
        point_conditions=tuple(d for _, d in spec.point_nonzero),
        strict_point=spec.strict_point,
        outputs=tuple(OutputDoc(o.name, o.doc, o.shape or ((o.size,) if o.size else ()), o.mask)
                      for o in spec.outputs),
        masks=tuple(MaskDoc(mk, tuple(o.name for o in spec.outputs_of(mk)), mk in returned)
                    for mk in spec.masks),
        masks_on_request=spec.returned_masks is not None,
        fit=None if red is None else FitDoc(red.min_count, red.failure, tuple(m for _, m in red.point_checks),
                                             red.note),
        claims=tuple(ClaimDoc(cid, where) for cid, where in evidence.claims),
        decided_by=evidence.decided_by,
        proofs=tuple(evidence.proofs),
        numerics=numerics(spec),
        fast=spec.fast is not None,
    )
