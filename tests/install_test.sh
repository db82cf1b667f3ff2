#!/bin/sh
# ctest install.InstalledCopyRunsWithoutTheSources:
# 1. `cmake --install` into a temporary prefix; the installed program and Python module run
#    from another directory with the whole source tree hidden (moved away: a private mount
#    namespace mounts an empty tmpfs over it, when unshare is allowed: root in CI), find their
#    data under the prefix, and fail naming that path when it is gone (never reading the
#    sources).
#    The module goes where Debian's python3 imports from: P/lib/python3.X/dist-packages; with
#    --prefix /usr/local (in a private mount namespace, a tmpfs over /usr/local, as root)
#    `import handsynth` works from /usr/bin/python3 without PYTHONPATH. The licence and the
#    copyright file are installed under P/share/doc/handsynth.
# 2. cpack refuses a -march=native build (HANDSYNTH_NATIVE=ON), naming the fix.
# 3. With HANDSYNTH_TEST_DEB=1 (.ci/run; needs root and the archive): `cpack -G DEB` of a
#    portable build (this one, or one configured with -DHANDSYNTH_NATIVE=OFF beside it); the
#    package holds the copyright file and the module under /usr/lib/python3/dist-packages, and
#    its binaries no AVX instructions (no ymm/zmm register: the x86-64 baseline); then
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
pyver=$(/usr/bin/python3 -c 'import sys; print("%d.%d" % sys.version_info[:2])')
pydir="lib/python$pyver/dist-packages"
grep -q "^License: Apache-2.0" "$prefix/share/doc/handsynth/copyright" ||
  { echo "FAIL: no copyright file under $prefix/share/doc/handsynth" >&2; exit 1; }
cmp -s "$src/LICENSE" "$prefix/share/doc/handsynth/LICENSE" ||
  { echo "FAIL: LICENSE not installed" >&2; exit 1; }
if [ "$python_built" = ON ]; then
  [ -f "$prefix/$pydir/handsynth/__init__.py" ] && [ ! -e "$prefix/lib/python3/dist-packages" ] ||
    { echo "FAIL: the module is not in $prefix/$pydir:" >&2; find "$prefix/lib" >&2; exit 1; }
  [ -f "$prefix/$pydir/handsynth/_handsynth.pyi" ] && [ -f "$prefix/$pydir/handsynth/py.typed" ] ||
    { echo "FAIL: the stub or py.typed is not installed beside the module" >&2; exit 1; }
fi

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
"$prefix/bin/handsynth" generate --poses "$prefix/share/handsynth/gestures.csv" --out sensed \
  --tess 4 --size 64x64 --camera back --mesh none --sensor kinect-azure --quiet --backend tbb
test -f sensed/maps/000000_back_sensor.png
"$prefix/bin/handsynth" sample --mode gestures --count 5 --out poses.csv --quiet
test "\$(wc -l <poses.csv)" = 6
if [ "$python_built" = ON ]; then
  PYTHONPATH="$prefix/$pydir" /usr/bin/python3 -c '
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

# --prefix /usr/local: Debian's python3 imports the module with no PYTHONPATH.
if [ "$python_built" = ON ]; then
  if [ "$(id -u)" = 0 ] && unshare -m true 2>/dev/null; then
    unshare -m sh -c "mount -t tmpfs tmpfs /usr/local &&
      cmake --install '$build' --prefix /usr/local >'$tmp/local.log' &&
      cd / && env -u PYTHONPATH /usr/bin/python3 -c '
import handsynth
assert handsynth.__file__ == \"/usr/local/$pydir/handsynth/__init__.py\", handsynth.__file__
assert handsynth.data_dir() == (\"/usr/local/share/handsynth\", \"installed\"), handsynth.data_dir()
handsynth.Synthesizer(tess=4, backend=\"tbb\").meshes(handsynth.rest_pose(count=1))
'" || { echo "FAIL: --prefix /usr/local: not importable by /usr/bin/python3" >&2; exit 1; }
    echo "--prefix /usr/local: ok (imported from /usr/local/$pydir)"
  else
    DESTDIR="$tmp/destdir" cmake --install "$build" --prefix /usr/local >"$tmp/local.log"
    [ -f "$tmp/destdir/usr/local/$pydir/handsynth/__init__.py" ] ||
      { echo "FAIL: --prefix /usr/local: module not in /usr/local/$pydir" >&2; exit 1; }
    env -u PYTHONPATH /usr/bin/python3 -c "import sys; assert '/usr/local/$pydir' in sys.path" ||
      { echo "FAIL: /usr/local/$pydir is not on /usr/bin/python3's path" >&2; exit 1; }
    echo "--prefix /usr/local: ok (module in /usr/local/$pydir, on sys.path; not imported: needs root)"
  fi
fi

# A -march=native build is never packaged.
native=$(sed -n 's/^HANDSYNTH_NATIVE:BOOL=//p' "$build/CMakeCache.txt")
if [ "$native" = ON ]; then
  if (cd "$build" && cpack -G DEB >"$tmp/refused.log" 2>&1); then
    echo "FAIL: cpack packaged a -march=native build" >&2; exit 1
  fi
  grep -q "DHANDSYNTH_NATIVE=OFF" "$tmp/refused.log" ||
    { echo "FAIL: cpack's refusal does not name the fix:" >&2; cat "$tmp/refused.log" >&2; exit 1; }
  rm -f "$build"/handsynth_*.deb
  # The AVX check below is real: on an AVX2 machine it sees the native build's instructions.
  if grep -qw avx2 /proc/cpuinfo &&
    ! objdump -d --no-show-raw-insn "$build/handsynth" | grep -q '%[yz]mm'; then
    echo "FAIL: no ymm/zmm instruction found in a -march=native build (the check is blind)" >&2
    exit 1
  fi
fi

if [ "${HANDSYNTH_TEST_DEB:-0}" = 1 ]; then
  pkgbuild="$build"
  if [ "$native" = ON ]; then
    # A portable build beside this one (kept: the next run rebuilds only what changed).
    pkgbuild="$build/portable-deb"
    cmake -S "$src" -B "$pkgbuild" -DCMAKE_BUILD_TYPE=Release -DHANDSYNTH_NATIVE=OFF \
      -DHANDSYNTH_WITH_TESTS=OFF -DHANDSYNTH_WITH_BENCH=OFF >"$tmp/portable.log" 2>&1 &&
      cmake --build "$pkgbuild" -j"$(nproc)" >>"$tmp/portable.log" 2>&1 ||
      { cat "$tmp/portable.log" >&2; exit 1; }
  fi
  rm -f "$pkgbuild"/handsynth_*.deb
  (cd "$pkgbuild" && cpack -G DEB >"$tmp/cpack.log" 2>&1) || { cat "$tmp/cpack.log" >&2; exit 1; }
  deb=$(ls "$pkgbuild"/handsynth_*.deb | head -n 1)
  dpkg-deb --field "$deb" Depends
  dpkg-deb -c "$deb" >"$tmp/contents.txt"
  for f in ./usr/share/doc/handsynth/copyright ./usr/bin/handsynth \
           ./usr/lib/python3/dist-packages/handsynth/__init__.py; do
    grep -q " $f\$" "$tmp/contents.txt" || { echo "FAIL: $f not in the package" >&2; exit 1; }
  done
  dpkg-deb -x "$deb" "$tmp/unpacked"
  grep -q "^License: Apache-2.0" "$tmp/unpacked/usr/share/doc/handsynth/copyright" &&
    grep -q "/usr/share/common-licenses/Apache-2.0" "$tmp/unpacked/usr/share/doc/handsynth/copyright" ||
    { echo "FAIL: the copyright file is not Apache-2.0's" >&2; exit 1; }
  for bin in "$tmp/unpacked/usr/bin/handsynth" "$tmp"/unpacked/usr/lib/python3/dist-packages/handsynth/_handsynth*.so; do
    [ -e "$bin" ] || continue
    if objdump -d --no-show-raw-insn "$bin" | grep -q '%[yz]mm'; then
      echo "FAIL: $bin holds AVX instructions (not the x86-64 baseline)" >&2; exit 1
    fi
  done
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
