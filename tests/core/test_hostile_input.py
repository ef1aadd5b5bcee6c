"""Every case of the hostile corpus (tests/hostile/corpus.py) ends in seconds with no traceback: a refusal in
its one expected line, whole; an awkward but valid input accepted in silence."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.hostile.corpus import ACCEPTED, REFUSED, Case

BIN = Path(sys.executable).parent


def run_case(case: Case, tmp_path: Path) -> tuple[int, str]:
    """(exit status, stderr) of the case run in ``tmp_path``; no traceback, no process left behind."""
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
    assert "Traceback" not in result.stderr + result.stdout, result.stderr
    leftover = subprocess.run(["pgrep", "-f", str(tmp_path)], capture_output=True, text=True).stdout.split()
    assert not leftover, f"processes left behind: {leftover}"
    return result.returncode, result.stderr.strip()


@pytest.mark.parametrize("case", REFUSED, ids=[c.id for c in REFUSED])
def test_hostile_input_is_refused_in_its_one_line(case: Case, tmp_path: Path):
    status, stderr = run_case(case, tmp_path)
    assert status == case.status, stderr
    assert stderr == case.message.replace("{dir}", str(tmp_path)), "the whole line, not a fragment of it"


@pytest.mark.parametrize("case", ACCEPTED, ids=[c.id for c in ACCEPTED])
def test_awkward_input_is_accepted_in_silence(case: Case, tmp_path: Path):
    assert run_case(case, tmp_path) == (0, "")
