"""``python -m codegen [--update]``: check (default) or rewrite the generated files in codegen/gen/.

Without ``--update`` the files are regenerated into a temporary directory and compared byte for byte with
the committed ones: exit 0 if identical, 1 with a unified diff if not. With ``--update`` codegen/gen/ is
rewritten. Either way every function is verified first; a refusal (an obligation that does not hold)
exits 2 with the reason.
"""

from __future__ import annotations

import argparse
import sys

from .generate import GEN_DIR, drift, render, write
from .verify import RefusedError


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    ap = argparse.ArgumentParser(prog="python -m codegen", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--update", action="store_true", help="rewrite codegen/gen/ instead of checking it")
    args = ap.parse_args(argv)
    try:
        if args.update:
            for path in write(GEN_DIR, render()):
                print(f"wrote {path}")
            return 0
        diff = drift(GEN_DIR)
    except RefusedError as exc:
        print(f"refused: {exc}", file=sys.stderr)
        return 2
    if diff:
        sys.stdout.write(diff)
        print("codegen/gen/ is out of date: run `python -m codegen --update`", file=sys.stderr)
        return 1
    print("codegen/gen/ is up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
