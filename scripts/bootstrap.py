#!/usr/bin/env python3
"""Bring a checkout from clone to a working ROS 2 Jazzy environment in ``.venv``.

Idempotent: every step records a fingerprint of its inputs under
``.venv/adrl-stamps`` and is skipped when the inputs have not changed, so a
re-run on an up-to-date checkout takes well under a second.

Steps:
1. check the machine has the build tools (cmake, a C/C++ compiler, make);
2. create ``.venv`` with the running CPython 3.11;
3. install the pinned dependencies (``requirements/lock.txt``);
4. repair the CMake exports of the ROS wheels (they point at the wheel
   builder's Python and numpy include directories);
5. build the interface packages with CMake and install them into the venv:
   ``src/adrl_interfaces``, and ``third_party/tf2_msgs`` (Jazzy has it, its
   wheels do not; third_party/README.md);
6. install the core (``adrl``) and the node packages, editable.

Uses only the standard library: it runs before anything is installed.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV = ROOT / ".venv"
STAMPS = VENV / "adrl-stamps"
LOCK = ROOT / "requirements" / "lock.txt"
INTERFACES = (ROOT / "src" / "adrl_interfaces", ROOT / "third_party" / "tf2_msgs")
"""Interface packages built into the venv, in dependency order."""
BUILD = ROOT / "build" / "bootstrap"
NODE_PACKAGES = ("adrl_ros", "adrl_env_node", "adrl_agent_node", "adrl_oracle_node", "adrl_recorder_node")
REQUIRED_TOOLS = {
    "cmake": "cmake (Debian: apt-get install cmake)",
    "make": "make (Debian: apt-get install make)",
    "cc": "a C compiler (Debian: apt-get install gcc)",
    "c++": "a C++ compiler (Debian: apt-get install g++)",
}
TEST_TOOLS = {
    "ip": "iproute2's ip, for the suite's simulated hosts (network namespaces, as root; Debian: apt-get install "
          "iproute2)",
}
"""Needed by the test suite only: named when missing; with CI=true (where a skip is a failure) an error."""
# Paths of the wheel builder baked into the wheels' exported CMake targets.
BUILDER_PYTHON_INCLUDE = "/opt/python/cp311-cp311/include/python3.11"
BUILDER_NUMPY_INCLUDE = "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include"


class BootstrapError(RuntimeError):
    """A setup step failed; the message says which and how to fix it."""


def log(message: str) -> None:
    """Announce a step that does work (skipped steps stay silent)."""
    print(f"[bootstrap] {message}", file=sys.stderr, flush=True)


def fingerprint(*paths: Path, extra: str = "") -> str:
    """Hash the contents of files (directories recursively) and a free-form tag."""
    digest = hashlib.sha256(extra.encode())
    for path in paths:
        files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
        for file in files:
            if "__pycache__" in file.parts or file.suffix == ".pyc" or ".egg-info" in str(file):
                continue
            digest.update(str(file.relative_to(ROOT)).encode())
            digest.update(file.read_bytes())
    return digest.hexdigest()


def up_to_date(step: str, stamp: str) -> bool:
    path = STAMPS / step
    return path.exists() and path.read_text() == stamp


def mark_done(step: str, stamp: str) -> None:
    STAMPS.mkdir(parents=True, exist_ok=True)
    (STAMPS / step).write_text(stamp)


def run(cmd: list[str], quiet: bool, **kwargs: object) -> None:
    """Run a command; on failure show its output and name the step."""
    result = subprocess.run(cmd, capture_output=quiet, text=True, **kwargs)  # type: ignore[call-overload]
    if result.returncode != 0:
        if quiet:
            sys.stderr.write(result.stdout or "")
            sys.stderr.write(result.stderr or "")
        raise BootstrapError(f"command failed with exit code {result.returncode}: {' '.join(cmd)}")


def check_tools() -> None:
    if sys.version_info[:2] != (3, 11):
        raise BootstrapError(
            f"CPython 3.11 is required (the ROS 2 Jazzy wheels are built for it), "
            f"got {sys.version.split()[0]} at {sys.executable}"
        )
    missing = [what for tool, what in REQUIRED_TOOLS.items() if shutil.which(tool) is None]
    if missing:
        raise BootstrapError("missing build tools: " + "; ".join(missing))
    missing = [what for tool, what in TEST_TOOLS.items() if shutil.which(tool) is None]
    if missing and os.environ.get("CI", "").lower() == "true":
        raise BootstrapError("missing what the test suite needs (CI=true): " + "; ".join(missing))
    if missing:
        log("the test suite's multi-host tests will skip; missing: " + "; ".join(missing))


def venv_python() -> Path:
    return VENV / "bin" / "python"


def create_venv(quiet: bool) -> None:
    if venv_python().exists():
        return
    log(f"creating {VENV}")
    run([sys.executable, "-m", "venv", str(VENV)], quiet)


def install_locked(quiet: bool) -> None:
    stamp = fingerprint(LOCK)
    if up_to_date("lock", stamp):
        return
    log("installing pinned dependencies (requirements/lock.txt)")
    run([str(venv_python()), "-m", "pip", "install", "-q", "-r", str(LOCK)], quiet)
    mark_done("lock", stamp)


def repair_cmake_exports(quiet: bool) -> None:
    """Point the wheels' exported CMake targets at this interpreter's include dirs."""
    stamp = fingerprint(LOCK, extra="cmake-repair-1")
    if up_to_date("cmake-repair", stamp):
        return
    query = "import sysconfig, numpy; print(sysconfig.get_paths()['include']); print(numpy.get_include())"
    out = subprocess.run([str(venv_python()), "-c", query], capture_output=True, text=True, check=True)
    python_include, numpy_include = out.stdout.split()
    if not (Path(python_include) / "Python.h").exists():
        raise BootstrapError(
            f"Python headers not found in {python_include}: install the CPython 3.11 development headers"
        )
    replacements = {BUILDER_NUMPY_INCLUDE: numpy_include, BUILDER_PYTHON_INCLUDE: python_include}
    repaired = 0
    for cmake_file in (VENV / "share").rglob("*.cmake"):
        text = cmake_file.read_text(errors="surrogateescape")
        new = text
        for old, fixed in replacements.items():
            new = new.replace(old, fixed)
        if new != text:
            cmake_file.write_text(new, errors="surrogateescape")
            repaired += 1
    log(f"repaired {repaired} CMake export files")
    mark_done("cmake-repair", stamp)


def ros_environment() -> dict[str, str]:
    env = dict(os.environ)
    env.setdefault("AMENT_PREFIX_PATH", str(VENV))
    env.setdefault("CMAKE_PREFIX_PATH", str(VENV))
    return env


def build_interfaces(quiet: bool) -> None:
    for source in INTERFACES:
        build_interface(source, quiet)


def build_interface(source: Path, quiet: bool) -> None:
    name = source.name
    stamp = fingerprint(source, LOCK)
    if up_to_date(f"interfaces-{name}", stamp):
        return
    log(f"building {name}")
    build_dir = BUILD / name
    if build_dir.exists():
        shutil.rmtree(build_dir)
    build_dir.mkdir(parents=True)
    env = ros_environment()
    run(
        [
            "cmake", str(source), f"-DCMAKE_PREFIX_PATH={VENV}", f"-DCMAKE_INSTALL_PREFIX={VENV}",
            f"-DPython3_EXECUTABLE={venv_python()}", "-DBUILD_TESTING=OFF",
        ],
        quiet, cwd=build_dir, env=env,
    )
    run(["make", f"-j{os.cpu_count() or 2}"], quiet, cwd=build_dir, env=env)
    run(["make", "install"], quiet, cwd=build_dir, env=env)
    mark_done(f"interfaces-{name}", stamp)


def install_packages(quiet: bool) -> None:
    paths = [ROOT / "pyproject.toml"] + [ROOT / "src" / name / "setup.py" for name in NODE_PACKAGES]
    stamp = fingerprint(*paths, LOCK)
    if up_to_date("packages", stamp):
        return
    log("installing adrl and the node packages (editable)")
    cmd = [str(venv_python()), "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation", "-e", str(ROOT)]
    for name in NODE_PACKAGES:
        cmd += ["-e", str(ROOT / "src" / name)]
    run(cmd, quiet)
    mark_done("packages", stamp)


KERNELS = ROOT / "src" / "adrl" / "kernels"
CONTINUOUS = ROOT / "src" / "adrl" / "continuous"
KERNEL_IMPORTS = (*(ROOT / "src" / "adrl" / "worlds" / name for name in ("greedy.py", "discovery.py")),
                  ROOT / "src" / "adrl" / "maps" / "tile_map.py",
                  *sorted((ROOT / "src" / "adrl" / "worlds" / "task_rules").glob("*.py")))
"""Sources outside kernels/ the kernels compile code from (numba's cache does not notice them change): the
greedy schedule, the discovery rule, Phi and each task's compiled rules."""


def compile_kernels(quiet: bool) -> None:
    """Compile the numba kernels once (adrl/kernels/warm.py, then adrl/continuous/warm.py): numba keys its cache by
    each source's size and time, so the stamps do too. The continuous kernels compile the tile kernels' helpers
    as well, so a change in kernels/ compiles both, and a change in continuous/ only the continuous ones."""
    sources = sorted(KERNELS.glob("*.py")) + list(KERNEL_IMPORTS)
    for name, label, folders, module in (("kernels", "tile", (KERNELS,), "adrl.kernels.warm"),
                                         ("continuous", "continuous", (KERNELS, CONTINUOUS), "adrl.continuous.warm")):
        mine = sources + (sorted(CONTINUOUS.glob("*.py")) if CONTINUOUS in folders else [])
        stamp = fingerprint(*mine, LOCK, extra=" ".join(f"{p.name}:{p.stat().st_mtime_ns}" for p in mine))
        if up_to_date(name, stamp):
            continue
        log(f"compiling the {label} numba kernels (once per machine and task; about 6 minutes for the tile ones)")
        for stale in (folders[-1] / "__pycache__").glob("*.nb[ic]"):
            stale.unlink()  # an old index may name types that moved: numba then fails reading it, not compiling anew
        run([str(venv_python()), "-m", module], quiet, env=ros_environment())
        mark_done(name, stamp)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quiet", action="store_true", help="hide the output of the build commands unless they fail")
    args = parser.parse_args(argv)
    try:
        check_tools()
        create_venv(args.quiet)
        install_locked(args.quiet)
        repair_cmake_exports(args.quiet)
        build_interfaces(args.quiet)
        install_packages(args.quiet)
        compile_kernels(args.quiet)
    except BootstrapError as err:
        print(f"bootstrap: error: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
