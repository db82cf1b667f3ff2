#!/bin/sh
# ctest's python.pytest: the Python front end's tests (tests/python) with the given
# interpreter. Skips (77) when pytest, numpy or torch is missing, unless
# HANDSYNTH_REQUIRE_PYTHON=1 (.ci/run), when that is a failure.
py="$1"
dir="$2"
if ! "$py" -c "import pytest, numpy, torch" 2>/dev/null; then
  if [ "${HANDSYNTH_REQUIRE_PYTHON:-0}" = 1 ]; then
    echo "python.pytest: $py lacks pytest, numpy or torch (python3-pytest python3-numpy python3-torch)" >&2
    exit 1
  fi
  echo "python.pytest: skipped: $py lacks pytest, numpy or torch" >&2
  exit 77
fi
cd "$dir" || exit 1
exec "$py" -m pytest -q -p no:cacheprovider "$dir"
