"""The project itself: setup, layout, the ROS-free core, colcon and docker files."""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
PYTHON = shutil.which("python3.11") or "/usr/bin/env python3"
ROS_MODULES = ("rclpy", "rosidl_runtime_py", "adrl_interfaces", "std_msgs", "nav_msgs", "geometry_msgs",
               "visualization_msgs", "diagnostic_msgs", "rcl_interfaces", "builtin_interfaces", "adrl_ros")


def test_core_imports_with_ros_absent():
    code = f"""
import importlib, pkgutil, sys
BLOCKED = {ROS_MODULES!r}
class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in BLOCKED:
            raise ImportError('ROS is absent: ' + name)
sys.meta_path.insert(0, Block())
import adrl
names = [m.name for m in pkgutil.walk_packages(adrl.__path__, 'adrl.')]
for name in names:
    importlib.import_module(name)
assert not [m for m in sys.modules if m.split('.')[0] in BLOCKED]
print(len(names))
"""
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert int(result.stdout) >= 20


def test_core_source_has_no_ros_import():
    pattern = re.compile(r"^\s*(import|from)\s+(" + "|".join(ROS_MODULES) + r")\b", re.M)
    offenders = [p for p in (ROOT / "src" / "adrl").rglob("*.py") if pattern.search(p.read_text())]
    assert offenders == []


def bootstrap(env=None):
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "bootstrap.py"), "--quiet"],
                          capture_output=True, text=True, env=env, cwd=ROOT)


def test_setup_is_idempotent():
    stamps = ROOT / ".venv" / "adrl-stamps"
    first = bootstrap()
    assert first.returncode == 0, first.stderr
    before = {p.name: (p.stat().st_mtime_ns, p.read_text()) for p in stamps.iterdir()}
    second = bootstrap()
    assert second.returncode == 0
    assert second.stderr == "" and second.stdout == "", "an up-to-date checkout does no work"
    assert {p.name: (p.stat().st_mtime_ns, p.read_text()) for p in stamps.iterdir()} == before
    assert set(before) == {"lock", "cmake-repair", "interfaces-adrl_interfaces", "interfaces-tf2_msgs", "packages",
                           "kernels", "continuous"}


def test_setup_names_a_missing_build_tool(tmp_path: Path):
    (tmp_path / "bin").mkdir()
    os.symlink(sys.executable, tmp_path / "bin" / "python3")
    result = bootstrap(env={"PATH": str(tmp_path / "bin"), "HOME": str(tmp_path)})
    assert result.returncode == 1
    assert "missing build tools: cmake" in result.stderr
    assert "C compiler" in result.stderr


def test_bootstrap_fingerprint_follows_file_contents(tmp_path: Path):
    sys.path.insert(0, str(ROOT / "scripts"))
    try:
        import bootstrap as bs
    finally:
        sys.path.pop(0)
    folder = ROOT / "build" / "fingerprint-test"
    folder.mkdir(parents=True, exist_ok=True)
    try:
        (folder / "a.msg").write_text("int32 x\n")
        first = bs.fingerprint(folder)
        assert bs.fingerprint(folder) == first
        (folder / "a.msg").write_text("int32 y\n")
        assert bs.fingerprint(folder) != first
    finally:
        shutil.rmtree(folder)


def console_scripts() -> set[str]:
    scripts = set()
    for setup in (ROOT / "src").glob("*/setup.py"):
        tree = ast.parse(setup.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and " = " in node.value:
                scripts.add(node.value.split(" = ")[0].strip())
    pyproject = (ROOT / "pyproject.toml").read_text()
    scripts.update(re.findall(r"^(\w+) = \"adrl", pyproject, re.M))
    return scripts


def test_every_node_package_follows_ament_python():
    for name in ("adrl_env_node", "adrl_agent_node", "adrl_oracle_node", "adrl_ros"):
        pkg = ROOT / "src" / name
        for part in ("package.xml", "setup.py", f"resource/{name}", f"{name}/__init__.py"):
            assert (pkg / part).exists(), f"{name} lacks {part}"
        assert 'format="3"' in (pkg / "package.xml").read_text()
    assert {"env_node", "agent_node", "oracle_node", "adrl"} <= console_scripts()


def test_docker_files_run_real_entry_points_and_copy_real_files():
    dockerfile = (ROOT / "docker" / "Dockerfile").read_text()
    for line in dockerfile.splitlines():
        if line.startswith("COPY"):
            for source in line.split()[1:-1]:
                assert (ROOT / source).exists(), f"Dockerfile copies missing {source}"
        if line.startswith("RUN python3"):
            assert "scripts/bootstrap.py" in line, "the image is set up by the README's setup step"
    compose = yaml.safe_load((ROOT / "docker" / "compose.yaml").read_text())
    assert {"oracle", "env", "agent_x", "agent_y"} <= set(compose["services"])
    scripts = console_scripts()
    for name, service in compose["services"].items():
        command = service["command"]
        assert command[0] in scripts, f"service {name} runs {command[0]}, not an entry point"
        if "--params-file" in command:
            params = command[command.index("--params-file") + 1]
            assert (ROOT / params.removeprefix("/adrl/")).exists()
        assert service["environment"]["ROS_DOMAIN_ID"] == "42"



def test_the_multi_host_compose_file_starts_each_part_of_the_shipped_launch_file():
    """docker/compose.hosts.yaml: host networking, and every node of launch/across_hosts.yaml as a service
    that runs `adrl launch ... --only NODE --key FILE` with that node's own key file (the launch file parses and
    needs no edits to load)."""
    from adrl.auth import key_file_name
    from adrl.cli import build_parser
    from adrl.runtime.launch_config import LaunchConfig

    compose = yaml.safe_load((ROOT / "docker" / "compose.hosts.yaml").read_text())
    config = LaunchConfig.load(ROOT / "launch" / "across_hosts.yaml")
    assert config.network.discovery == "static" and config.domain_id is not None
    parts = set()
    for name, service in compose["services"].items():
        assert service["network_mode"] == "host", name
        command = service["command"]
        assert command[0] == "adrl"
        args = build_parser().parse_args(command[1:])
        if command[1] == "launch":
            assert Path(args.config).name == "across_hosts.yaml"
            assert [p.name for p in args.key] == [key_file_name(node) for node in args.only], name
            parts.update(args.only)
    assert parts == {"oracle", "env", "agent:x", "agent:y"}


@pytest.mark.slow
def test_colcon_build_of_the_workspace(tmp_path: Path):
    venv = Path(sys.prefix)
    assert (ROOT / "ros2_ws" / "src").resolve() == (ROOT / "src").resolve()
    env = dict(os.environ, AMENT_PREFIX_PATH=str(venv))
    result = subprocess.run(
        [str(venv / "bin" / "colcon"), "build", "--build-base", str(tmp_path / "build"), "--install-base",
         str(tmp_path / "install"), "--cmake-args", f"-DPython3_EXECUTABLE={venv / 'bin' / 'python'}",
         "-DBUILD_TESTING=OFF"],
        cwd=ROOT / "ros2_ws", env={**env, "COLCON_LOG_PATH": str(tmp_path / "log")}, capture_output=True, text=True,
        timeout=600,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    assert "6 packages finished" in result.stdout
    assert (tmp_path / "install" / "adrl_interfaces").is_dir()


HEAVY_MODULES = ("numpy", "numba", "pydantic", "yaml", "scipy", "matplotlib", "rliable", "mcap", "rclpy", "ray")


def _imported_by(argv: list[str]) -> set[str]:
    """The heavy modules a CLI call with ``argv`` imports (its output discarded)."""
    code = (f"import contextlib, io, sys\nfrom adrl.cli import main\nwith contextlib.redirect_stdout(io.StringIO()):\n"
            f"    try:\n        main({argv!r})\n    except SystemExit:\n        pass\n"
            f"print(' '.join(m for m in {HEAVY_MODULES!r} if m in sys.modules))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return set(result.stdout.split())


def test_the_cli_help_imports_nothing_heavy_and_a_command_only_what_it_needs():
    """`adrl --help` within 0.3 s (issue #36): it imports none of the libraries a command needs (numpy and
    numba alone took 0.3 s), and a command's --help fills in its own arguments only."""
    assert _imported_by(["--help"]) == set()
    assert _imported_by(["info", "--help"]) == set()
    assert "numba" not in _imported_by(["run", "--help"])
    parser = __import__("adrl.cli", fromlist=["build_parser"]).build_parser("map")
    with pytest.raises(SystemExit):
        parser.parse_args(["run", "--episodes", "3"])  # run's arguments were not filled in
    assert parser.parse_args(["map", "g1"]).map == "g1"
