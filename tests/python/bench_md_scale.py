"""The FMPy side of the scale benchmark of `cargo xtask bench`: how long
`fmpy.read_model_description` takes on one FMU, typically a copy of
NonlinearController.fmu whose modelDescription.xml holds many extra variables.

The call is timed with time.perf_counter inside this process, so starting Python and
importing FMPy are not part of the figure; it is made once, with FMPy's defaults (the
XML is validated against the schema, as `fmpy info` and `simulate_fmu` do).

It is a script, not a test. It prints one JSON object on stdout (the time in seconds
and the number of variables FMPy read, so the caller can check that it read them all):

    .venv/bin/python tests/python/bench_md_scale.py FILE.fmu
"""

from __future__ import annotations

import argparse
import json
import platform
import sys
import time
from pathlib import Path

import fmpy


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fmu", type=Path, help="the .fmu file to read")
    args = parser.parse_args()
    if not args.fmu.is_file():
        sys.exit(f"error: {args.fmu} does not exist")

    started = time.perf_counter()
    md = fmpy.read_model_description(str(args.fmu))
    elapsed = time.perf_counter() - started

    print(
        json.dumps(
            {
                "reader": "fmpy.read_model_description",
                "fmpy_version": fmpy.__version__,
                "python_version": platform.python_version(),
                "fmu": str(args.fmu),
                "variables": len(md.modelVariables),
                "seconds": elapsed,
            },
            indent=2,
        )
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
