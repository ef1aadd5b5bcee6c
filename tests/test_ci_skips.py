"""With CI=true a skipped test fails the run and is named (tests/conftest.py); without it a skip is a skip."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest_plugins = ("pytester",)

SKIPPING = """
import pytest

def test_runs():
    pass

def test_needs_a_prerequisite():
    pytest.skip("simulated hosts need iproute2's ip command")
"""


@pytest.mark.parametrize("ci, exit_code", [("true", pytest.ExitCode.TESTS_FAILED), ("", pytest.ExitCode.OK)])
def test_a_skip_fails_the_run_only_under_ci(ci: str, exit_code: int, pytester: pytest.Pytester,
                                            monkeypatch: pytest.MonkeyPatch):
    monkeypatch.setenv("CI", ci)
    pytester.makeconftest((Path(__file__).parent / "conftest.py").read_text())
    pytester.makepyfile(test_prerequisite=SKIPPING)
    result = pytester.runpytest_subprocess("-q")
    assert result.ret == exit_code
    named = "CI=true: a skip is a failure: test_prerequisite.py::test_needs_a_prerequisite: simulated hosts need " \
            "iproute2's ip command"
    assert (named in result.stdout.str()) == (ci == "true"), result.stdout.str()
