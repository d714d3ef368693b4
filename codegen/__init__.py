"""Verified code generation: C99 and numpy functions printed by sympy from certified expressions.

* :mod:`codegen.spec` -- what a function is: claims, parameters and checks, point input, intermediate values,
  outputs as proved branches;
* :mod:`codegen.functions` -- the specs of the generated library (``specs()``, ``spec(name)``), one
  module per family of functions, built from :mod:`proofs`;
* :mod:`codegen.verify` -- runs the claims and proves every emitted branch (``verify``, ``RefusedError``);
* :mod:`codegen.docs` -- one documentation model per function (``FunctionDoc``), printed as the C comment
  and as the numpy docstring;
* :mod:`codegen.generate` -- ``render``, ``write``, ``drift``; ``python -m codegen [--update]``;
* :mod:`codegen.cbuild` -- compile the C with the strict flags, load it with cffi, call it on numpy arrays;
* :mod:`codegen.gen` -- the generated files (``catadioptric.h``, ``catadioptric.c``, ``catadioptric_np``).

Importing this package is cheap on purpose: the generated numpy module (``codegen.gen.catadioptric_np``)
needs only numpy at run time.
"""
