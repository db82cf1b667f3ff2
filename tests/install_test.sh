#!/bin/sh
# ctest install.InstalledCopyRunsWithoutTheSources (issue 13):
# 1. `cmake --install` into a temporary prefix; the installed program and Python module run
#    from another directory with the whole source tree hidden (moved away: a private mount
#    namespace mounts an empty tmpfs over it, when unshare is allowed: root in CI), find their
#    data under the prefix, and fail naming that path when it is gone (never reading the
#    sources).
# 2. With HANDSYNTH_TEST_DEB=1 (.ci/run; needs root and the archive): `cpack -G DEB`, then
#    `apt-get install ./handsynth_*.deb` on this machine, the installed /usr/bin/handsynth and
#    `import handsynth` from /usr/bin/python3 run, and the package is removed again.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR PYTHON_BUILT(ON|OFF)
set -eu
build=$(realpath "$1")
src=$(realpath "$2")
python_built=$3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
cmake --install "$build" --prefix "$prefix" >"$tmp/install.log"

cat >"$tmp/inner.sh" <<INNER
set -eu
cd "$tmp"
if [ -n "\${HIDDEN:-}" ] && [ -n "\$(ls -A "\$HIDDEN")" ]; then
  echo "FAIL: \$HIDDEN is still visible" >&2; exit 1
fi
"$prefix/bin/handsynth" info >info.txt
grep -q "^data     $prefix/share/handsynth (installed)\$" info.txt ||
  { echo "FAIL: data not found beside the installed program:" >&2; cat info.txt >&2; exit 1; }
"$prefix/bin/handsynth" generate --poses "$prefix/share/handsynth/poses.csv" --chunk 8 \
  --out out --tess 4 --size 32x32 --camera back --quiet --backend tbb
test "\$(wc -l <out/manifest.jsonl)" -gt 0
"$prefix/bin/handsynth" sample --mode gestures --count 5 --out poses.csv --quiet
test "\$(wc -l <poses.csv)" = 6
if [ "$python_built" = ON ]; then
  PYTHONPATH="$prefix/lib/python3/dist-packages" /usr/bin/python3 -c '
import handsynth
directory, origin = handsynth.data_dir()
assert origin == "installed" and directory == "$prefix/share/handsynth", (directory, origin)
out = handsynth.Synthesizer(tess=4, backend="tbb").render(handsynth.rest_pose(count=1), size=(32, 32))
assert (out["depth"] < float("inf")).any()
assert "tubes" in handsynth.profiles()
'
fi
# Without its data, the installed copy fails naming where it looked (it never reads the sources).
mv "$prefix/share/handsynth" "$prefix/share/moved"
if "$prefix/bin/handsynth" info >missing.txt 2>&1; then
  echo "FAIL: ran without its data" >&2; exit 1
fi
grep -q "$prefix/share/handsynth/profiles/default.json" missing.txt ||
  { echo "FAIL: the message does not name the installed data path:" >&2; cat missing.txt >&2; exit 1; }
mv "$prefix/share/moved" "$prefix/share/handsynth"
echo "installed copy: ok (hidden: \${HIDDEN:-nothing})"
INNER

if [ "$(id -u)" = 0 ] && unshare -m true 2>/dev/null; then
  case "$tmp/" in
  "$src"/*) hide="$src/data" ;; # the temporary prefix is inside the sources: hide their data
  *) hide="$src" ;;
  esac
  unshare -m sh -c "mount -t tmpfs tmpfs '$hide' && HIDDEN='$hide' sh '$tmp/inner.sh'"
else
  echo "note: cannot hide the source tree here (needs root and unshare); checked the rest"
  sh "$tmp/inner.sh"
fi

if [ "${HANDSYNTH_TEST_DEB:-0}" = 1 ]; then
  (cd "$build" && cpack -G DEB >"$tmp/cpack.log" 2>&1) || { cat "$tmp/cpack.log" >&2; exit 1; }
  deb=$(ls "$build"/handsynth_*.deb | head -n 1)
  dpkg-deb --field "$deb" Depends
  export DEBIAN_FRONTEND=noninteractive
  apt-get install -y "$deb" >"$tmp/apt.log" 2>&1 || { cat "$tmp/apt.log" >&2; exit 1; }
  status=0
  (cd / && /usr/bin/handsynth info | grep -q "^data     /usr/share/handsynth (installed)\$") ||
    status=1
  if [ "$python_built" = ON ]; then
    (cd / && env -u PYTHONPATH /usr/bin/python3 -c '
import handsynth
assert handsynth.data_dir() == ("/usr/share/handsynth", "installed"), handsynth.data_dir()
handsynth.Synthesizer(tess=4, backend="tbb").meshes(handsynth.rest_pose(count=2))
') || status=1
  fi
  apt-get remove -y handsynth >/dev/null 2>&1 || true
  [ $status = 0 ] || { echo "FAIL: the installed .deb did not run" >&2; exit 1; }
  echo ".deb: ok ($(basename "$deb"))"
fi
