"""Write the API reference of stereors (numpydoc docstrings) to docs/api/ with pdoc; exit 1 if
pdoc warned about anything (an annotation it cannot resolve, a docstring it cannot parse, a
module it cannot import), after listing every warning.

    .venv/bin/python docs/make_api.py [OUTPUT_DIR]
"""

from __future__ import annotations

import shutil
import sys
import warnings
from pathlib import Path

import pdoc
import pdoc.render


def main() -> int:
    out = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parent / "api")
    shutil.rmtree(out, ignore_errors=True)
    pdoc.render.configure(docformat="numpy", search=True, show_source=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc("stereors", output_directory=out)
    for w in caught:
        print(f"{w.category.__name__}: {w.message}", file=sys.stderr)
    if caught:
        print(f"{len(caught)} warning(s): the API reference is not clean", file=sys.stderr)
        return 1
    print(f"API reference written to {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
