"""Region of attraction, 1-D: the rig configuration's boundary along theta0, computed
through the FMUs by `cosim sweep`, against an independent SciPy bisection.

The rig configuration is the default scenario: coupled plant (Table 1), controller
sampled at 20 ms with backward-difference rates, no delay, no saturation, the true
theta and z connected. Runs start at (theta0, 0, 0, 0) and last 10 s.

Success: |theta| < pi/2 at every 20 ms communication point, and at every point with
t >= 8 s, |theta| < 0.05 rad and |z| < 0.2 m. The boundary is the largest theta0 such
that every theta0' in (0, theta0] succeeds, as far as sampled: a scan in steps of
0.02 rad, then bisection of the first failing interval down to 0.001 rad.

To keep the test short the Python scan covers only the window [0.50, 1.56] (stopping
at its first failure), and a few points below the window are checked to succeed.
"""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
from scipy.integrate import solve_ivp

from fmu_support import CONTROLLER_FMU, PLANT_FMU, REPO_ROOT, STEP, require_file
from reference import ControllerParams, PlantParams, SampledController, plant_rhs

RTOL = 1e-9
ATOL = 1e-11
N_STEPS = 500  # 10 s
SETTLE_FROM = 400  # t = 8 s
THETA_SETTLED = 0.05
Z_SETTLED = 0.2

SCAN_STEP = 0.02
SCAN_FIRST = 25  # 0.50 rad, as a multiple of SCAN_STEP
SCAN_LAST = 78  # 1.56 rad
BELOW_WINDOW = (0.02, 0.1, 0.25, 0.4)
RESOLUTION = 0.001
AGREEMENT = 0.01  # rad


def succeeds(theta0: float, nonlinear: bool) -> bool:
    """The success criterion on the reference sampled closed loop, stopping at the
    first communication point that breaks it."""
    plant = PlantParams()
    ctl = SampledController(ControllerParams(nonlinear=nonlinear))
    x = np.array([theta0, 0.0, 0.0, 0.0])
    for k in range(N_STEPS + 1):
        if not abs(x[0]) < math.pi / 2:
            return False
        if k >= SETTLE_FROM and not (abs(x[0]) < THETA_SETTLED and abs(x[2]) < Z_SETTLED):
            return False
        if not np.all(np.isfinite(x)):
            return False
        if k == N_STEPS:
            return True
        u = ctl.outputs(float(x[0]), float(x[2]))["u"]
        ctl.step()
        sol = solve_ivp(
            plant_rhs,
            (k * STEP, (k + 1) * STEP),
            x,
            method="DOP853",
            rtol=RTOL,
            atol=ATOL,
            args=(u, plant),
        )
        if not sol.success:
            return False
        x = sol.y[:, -1]
    raise AssertionError("unreachable")


def python_boundary(nonlinear: bool) -> tuple[float, float]:
    """(last success, first failure) of the scan + bisection over the window."""
    law = "nonlinear" if nonlinear else "linear"
    for theta0 in BELOW_WINDOW:
        assert succeeds(theta0, nonlinear), f"{law}: theta0 = {theta0} below the scan window fails"
    lo = None
    hi = math.pi / 2  # fails at t = 0 by the criterion: closes the scan
    for k in range(SCAN_FIRST, SCAN_LAST + 1):
        theta0 = k * SCAN_STEP
        if succeeds(theta0, nonlinear):
            lo = theta0
        else:
            hi = theta0
            break
    assert lo is not None, f"{law}: the first point of the scan window, {SCAN_FIRST * SCAN_STEP} rad, fails"
    while hi - lo > RESOLUTION:
        mid = 0.5 * (lo + hi)
        if succeeds(mid, nonlinear):
            lo = mid
        else:
            hi = mid
    return lo, hi


def test_rig_boundary_agrees_with_scipy_bisection(tmp_path):
    require_file(PLANT_FMU)
    require_file(CONTROLLER_FMU)
    out = tmp_path / "sweep.json"
    # The FMU sweep runs in the background while the Python reference computes.
    proc = subprocess.Popen(
        [
            "cargo", "run", "--release", "-q", "-p", "cosim", "--",
            "sweep", "--config", "rig", "--law", "both", "--out", str(out),
        ],
        cwd=REPO_ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        reference = {law: python_boundary(law == "nonlinear") for law in ("linear", "nonlinear")}
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, f"cosim sweep failed ({proc.returncode}):\n{stdout}\n{stderr}"

    data = json.loads(out.read_text())
    assert data["format"] == "cosim-sweep"
    found = {b["law"]: b for b in data["results"]["boundaries"] if b["configuration"] == "rig"}
    assert set(found) == {"linear", "nonlinear"}, data["results"]

    for law, (py_lo, py_hi) in reference.items():
        fmu = found[law]
        print(
            f"{law}: SciPy {py_lo:.4f} / {py_hi:.4f}, FMU {fmu['boundary']:.4f} / {fmu['first_failure']:.4f}"
        )
        assert abs(py_lo - fmu["boundary"]) < AGREEMENT, (
            f"{law}: SciPy boundary {py_lo:.4f} (first failure {py_hi:.4f}) vs FMU boundary "
            f"{fmu['boundary']:.4f} (first failure {fmu['first_failure']:.4f}, {fmu['failure']})"
        )
