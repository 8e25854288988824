"""The FMPy side of the single-FMU runs of `cargo xtask bench`: one
`fmpy.simulate_fmu` of an FMU, as a whole process (the caller times it from spawn to
exit, as it times `cosim run`).

It is a script, not a test. It runs the FMU with the given times, input file and
interface, and prints one JSON object on stdout: the rows FMPy returned and the last
time, so the caller can check that it ran to the end.

    .venv/bin/python tests/python/bench_fmpy_run.py FILE.fmu --stop-time 1000 \
        --output-interval 0.001 [--input-file IN.csv] [--model-exchange --solver CVode --rtol 1e-6]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import fmpy
from fmpy.util import read_csv


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("fmu", type=Path)
    parser.add_argument("--stop-time", type=float, required=True)
    parser.add_argument("--output-interval", type=float, required=True)
    parser.add_argument("--input-file", type=Path)
    parser.add_argument("--model-exchange", action="store_true")
    parser.add_argument("--solver", default="CVode")
    parser.add_argument("--rtol", type=float)
    args = parser.parse_args()
    if not args.fmu.is_file():
        sys.exit(f"error: {args.fmu} does not exist")
    signals = read_csv(str(args.input_file)) if args.input_file else None
    result = fmpy.simulate_fmu(
        str(args.fmu),
        fmi_type="ModelExchange" if args.model_exchange else "CoSimulation",
        stop_time=args.stop_time,
        output_interval=args.output_interval,
        input=signals,
        solver=args.solver,
        relative_tolerance=args.rtol,
    )
    print(json.dumps({"rows": int(len(result)), "last_time": float(result["time"][-1]), "fmpy": fmpy.__version__}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
