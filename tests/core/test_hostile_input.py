"""Every case of the hostile corpus (tests/hostile/corpus.py) ends in seconds, in one line, with no traceback."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tests.hostile.corpus import CASES, Case

BIN = Path(sys.executable).parent


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_hostile_input_is_refused_in_one_line(case: Case, tmp_path: Path):
    for name, content in case.files.items():
        data = content.replace("{dir}", str(tmp_path)) if isinstance(content, str) else content
        (tmp_path / name).write_bytes(data.encode() if isinstance(data, str) else data)
    env = dict(os.environ, PATH=f"{BIN}{os.pathsep}{os.environ.get('PATH', '')}")
    if case.shell:
        cmd: list[str] | str = ["bash", "-o", "pipefail", "-c", case.shell]
    else:
        cmd = [str(BIN / "adrl"), *(a.replace("{dir}", str(tmp_path)) for a in case.args)]
    result = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60,
                            start_new_session=True)
    stderr = result.stderr.strip()
    assert "Traceback" not in result.stderr + result.stdout, result.stderr
    assert result.returncode == case.status, stderr
    if case.status == 0:
        assert stderr == ""
        return
    assert len(stderr.splitlines()) == 1, f"expected one line on stderr, got:\n{stderr}"
    assert re.search(case.message, stderr), stderr
    leftover = subprocess.run(["pgrep", "-f", str(tmp_path)], capture_output=True, text=True).stdout.split()
    assert not leftover, f"processes left behind: {leftover}"
