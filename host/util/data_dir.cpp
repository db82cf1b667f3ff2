#include "host/util/data_dir.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

#if !defined(HANDSYNTH_DATA_DIR) || !defined(HANDSYNTH_BUILD_DIR)
#error "HANDSYNTH_DATA_DIR (the source tree's data/) and HANDSYNTH_BUILD_DIR must be defined"
#endif
// Installed data relative to the directory of the program and of the Python module (set by
// CMakeLists.txt from the install directories).
#ifndef HANDSYNTH_DATA_FROM_BIN
#define HANDSYNTH_DATA_FROM_BIN "../share/handsynth"
#endif
#ifndef HANDSYNTH_DATA_FROM_PYTHON
#define HANDSYNTH_DATA_FROM_PYTHON "../../../../share/handsynth"
#endif

namespace hs {

namespace fs = std::filesystem;

namespace {

// The file this code was loaded from: the Python module (a shared object) or the program.
fs::path thisImage() {
  Dl_info info{};
  std::error_code ec;
  if (dladdr(reinterpret_cast<void*>(&dataDirOrigin), &info) && info.dli_fname &&
      std::string(info.dli_fname).find(".so") != std::string::npos)
    return fs::canonical(info.dli_fname, ec);
  return fs::canonical("/proc/self/exe", ec);
}

struct Found {
  std::string dir;
  const char* origin;
};

// The source tree's data serves only binaries inside the build tree: an installed copy never
// reads the sources (it finds its own data or fails naming where it looked).
const Found& installedOrSource() {
  static const Found found = [] {
    const fs::path image = thisImage();
    std::string looked;
    if (!image.empty()) {
      for (const char* rel : {HANDSYNTH_DATA_FROM_BIN, HANDSYNTH_DATA_FROM_PYTHON}) {
        const fs::path dir = (image.parent_path() / rel).lexically_normal();
        std::error_code ec;
        if (fs::is_regular_file(dir / "profiles" / "default.json", ec))
          return Found{dir.string(), "installed"};
        if (looked.empty()) looked = dir.string();
      }
      const std::string build = fs::path(HANDSYNTH_BUILD_DIR).lexically_normal().string();
      if (image.string().compare(0, build.size(), build) == 0)
        return Found{HANDSYNTH_DATA_DIR, "source tree"};
    }
    return Found{looked.empty() ? std::string(HANDSYNTH_DATA_DIR) : looked, "missing"};
  }();
  return found;
}

const char* environmentDir() {
  // An empty value counts as unset (a shell's `HANDSYNTH_DATA_DIR= cmd` would otherwise send
  // every lookup to /profiles).
  const char* dir = std::getenv("HANDSYNTH_DATA_DIR");
  return dir && *dir ? dir : nullptr;
}

} // namespace

std::string dataDir() {
  if (const char* dir = environmentDir()) return dir;
  return installedOrSource().dir;
}

const char* dataDirOrigin() {
  if (environmentDir()) return "environment";
  return installedOrSource().origin;
}

} // namespace hs
