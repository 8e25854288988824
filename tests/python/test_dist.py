"""The multi-platform archives of target/dist (`cargo xtask dist`): both FMI checkers
are clean on all four, FMPy sees both platforms in each, and FMPy on Linux still runs
them (it picks the Linux binary) with exactly the numbers of the Linux-only archives
of target/fmu."""

import re
import subprocess

import pytest
from fmpy import simulate_fmu, supported_platforms

from fmu_support import FMU_DIR, REPO_ROOT, Fmu, fmpy_closed_loop, venv_tool

DIST_DIR = REPO_ROOT / "target" / "dist"

# standard: (the checkers' name for it, where `cargo xtask fmus` puts its archives)
STANDARDS = {
    "fmi2": ("FMI-2.0", FMU_DIR),
    "fmi3": ("FMI-3.0", FMU_DIR / "fmi3"),
}
ARCHIVES = [
    pytest.param(standard, name, id=f"{standard}-{name}")
    for standard in STANDARDS
    for name in ("InvertedPendulum", "NonlinearController")
]


def dist_archive(standard, name):
    path = DIST_DIR / standard / f"{name}.fmu"
    if not path.is_file():
        pytest.fail(f"{path} does not exist: run `cargo xtask dist` in {REPO_ROOT}", pytrace=False)
    return path


def run(cmd):
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    return proc, proc.stdout + proc.stderr


@pytest.mark.parametrize("standard, name", ARCHIVES)
def test_fmpy_validate_is_clean(standard, name):
    proc, out = run([venv_tool("fmpy"), "validate", str(dist_archive(standard, name))])
    assert proc.returncode == 0, f"fmpy validate exited {proc.returncode}:\n{out}"
    assert "No problems found." in out, out


@pytest.mark.parametrize("standard, name", ARCHIVES)
def test_fmutool_check_is_clean(standard, name):
    proc, out = run([venv_tool("fmutool"), "-input", str(dist_archive(standard, name)), "-check"])
    assert proc.returncode == 0, f"fmutool -check exited {proc.returncode}:\n{out}"
    bad = [line for line in out.splitlines() if re.match(r"\s*(ERROR|WARNING|FATAL|CRITICAL)\b", line, re.IGNORECASE)]
    assert not bad, "fmutool reported:\n" + "\n".join(bad)
    assert f"compliant with {STANDARDS[standard][0]}" in out, out
    assert "No semantic error" in out, out


@pytest.mark.parametrize("standard, name", ARCHIVES)
def test_fmpy_sees_linux_and_windows_binaries(standard, name):
    # FMPy names the platforms in FMI 2.0's words for both standards; for FMI 3.0 it
    # finds them in binaries/x86_64-linux and binaries/x86_64-windows.
    platforms = supported_platforms(str(dist_archive(standard, name)))
    assert sorted(platforms) == ["linux64", "win64"], platforms


@pytest.mark.parametrize("standard", list(STANDARDS))
def test_fmpy_on_linux_runs_the_plant_as_the_linux_only_archive_does(standard):
    options = dict(stop_time=2.0, output_interval=0.02, start_values={"theta0": 0.1, "u": 0.5})
    dist = simulate_fmu(str(dist_archive(standard, "InvertedPendulum")), **options)
    linux_only = simulate_fmu(str(STANDARDS[standard][1] / "InvertedPendulum.fmu"), **options)
    assert len(dist) == 101
    assert dist.dtype.names == linux_only.dtype.names
    for column in dist.dtype.names:
        assert (dist[column] == linux_only[column]).all(), column
    assert abs(dist["theta"][-1]) > 0.2, "the plant did not move"


def test_fmpy_closed_loop_through_the_dist_archives_matches_target_fmu(tmp_path):
    def loop(directory, label):
        plant = Fmu(directory / "InvertedPendulum.fmu", tmp_path / f"{label}-plant")
        controller = Fmu(directory / "NonlinearController.fmu", tmp_path / f"{label}-controller")
        return fmpy_closed_loop(plant, controller, {"theta0": 1.0}, {"nonlinear": True}, n_steps=100)

    dist_archive("fmi2", "InvertedPendulum")
    assert loop(DIST_DIR / "fmi2", "dist") == loop(FMU_DIR, "fmu")
