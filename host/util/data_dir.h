// handsynth: where the bundled data (profiles, gestures, default poses, example cameras) is:
// $HANDSYNTH_DATA_DIR when set and not empty; else beside the binary that holds this code, in
// the installed layout (`cmake --install`: <prefix>/bin/handsynth and the Python module under
// <prefix>/<python dir>/handsynth/ find <prefix>/share/handsynth); else, for binaries inside
// the build tree only, the source tree's data/. So an installed copy runs with the sources
// moved away, and never reads them.
#pragma once

#include <string>

namespace hs {

std::string dataDir();

// Which of them dataDir() took (for --version and tests): "environment", "installed",
// "source tree", or "missing" (an installed copy without its data: dataDir() is where it
// looked first, so the first file read names it).
const char* dataDirOrigin();

} // namespace hs
