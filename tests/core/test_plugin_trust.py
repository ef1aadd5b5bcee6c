"""A run folder or a log that names plugin learners is not read (so nothing of it is imported) without
--trust-plugins: `adrl launch --resume` and `adrl rerun` say which module they would import."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

from adrl.errors import ConfigError
from adrl.logs import rerun as rerun_module
from adrl.names import LAUNCH_FILE_COPY
from adrl.runtime.launch_config import LaunchConfig, check_trusted

ADRL = str(Path(sys.executable).parent / "adrl")
PLUGIN = "import pathlib, os\npathlib.Path(os.environ['MARKER']).write_text('imported')\n"


def recorded_launch(learner: str) -> dict:
    raw = LaunchConfig().to_dict()
    raw["agents"] = [{"id": "x", "learner": learner}, {"id": "y", "learner": "jal"}]
    return raw


def test_a_record_naming_a_plugin_is_refused_in_one_line_naming_its_module():
    with pytest.raises(ConfigError) as refused:
        check_trusted(recorded_launch("evil_module:Learner"), "RUN/launch.json", trusted=False)
    message = str(refused.value)
    assert "\n" not in message and "module 'evil_module'" in message and "--trust-plugins" in message
    check_trusted(recorded_launch("jal-ad@0.1"), "RUN/launch.json", trusted=False)  # nothing to import: read


@pytest.fixture
def plugin_folder(tmp_path):
    (tmp_path / "marker_plugin.py").write_text(PLUGIN)
    marker = tmp_path / "imported.txt"
    env = {**os.environ, "PYTHONPATH": f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
           "MARKER": str(marker)}
    return env, marker


@pytest.mark.parametrize("trusted", [False, True])
def test_launch_resume_imports_a_plugin_only_with_trust_plugins(tmp_path, plugin_folder, trusted):
    env, marker = plugin_folder
    out = tmp_path / "run"
    out.mkdir()
    (out / LAUNCH_FILE_COPY).write_text(json.dumps(recorded_launch("marker_plugin:Learner")))
    args = [ADRL, "launch", "--resume", str(out), *(["--trust-plugins"] if trusted else [])]
    done = subprocess.run(args, capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode != 0  # the module has no Learner: refused after the import, when trusted
    assert marker.exists() == trusted
    if not trusted:
        assert done.stderr.strip().count("\n") == 0 and "module 'marker_plugin'" in done.stderr
        assert "--trust-plugins" in done.stderr


def test_rerun_of_a_log_naming_a_plugin_imports_nothing_without_trust(monkeypatch, plugin_folder):
    env, marker = plugin_folder
    monkeypatch.setenv("MARKER", env["MARKER"])
    monkeypatch.syspath_prepend(str(marker.parent))
    log = SimpleNamespace(run={"launch": recorded_launch("marker_plugin:Learner")})
    monkeypatch.setattr(rerun_module, "read_info", lambda path: log)
    with pytest.raises(ConfigError, match="module 'marker_plugin'"):
        rerun_module.rerun("run.mcap")
    assert not marker.exists()
    with pytest.raises(ConfigError, match="has no 'Learner'"):
        rerun_module.rerun("run.mcap", trust_plugins=True)
    assert marker.exists()
