"""Shared fixtures of the Python front end's tests: the CLI to compare against."""

import os
import subprocess

import pytest

CLI = os.environ.get("HANDSYNTH_CLI", "")
SOURCE = os.environ.get("HANDSYNTH_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))


def run_cli(*args):
    """Runs the handsynth program; fails the test with its stderr when it fails."""
    if not CLI:
        pytest.fail("HANDSYNTH_CLI is not set (run through ctest)")
    result = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result


@pytest.fixture
def cli():
    return run_cli


@pytest.fixture
def source_dir():
    return SOURCE
