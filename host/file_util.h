// handsynth: output files that appear whole or not at all.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>

namespace hs {

// Writes to a temporary file beside `path` and renames it into place on commit(). If the
// object is destroyed without commit() (an exception, a failed write), the temporary is
// removed and any existing file at `path` is left as it was. Every failed write, flush or
// close throws hs::Error naming `path` (a full disk included).
class AtomicFile {
public:
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, size_t size);
  void write(const std::string& text) { write(text.data(), text.size()); }
  // Overwrite bytes already written at `offset` (e.g. a header whose counts are known only at
  // the end), then continue appending at the end.
  void rewriteAt(size_t offset, const void* data, size_t size);
  void commit();
  const std::string& path() const { return path_; }

private:
  std::string path_, temp_path_;
  std::FILE* file_ = nullptr;
  bool committed_ = false;
};

// Write a whole file atomically.
void writeFileAtomic(const std::string& path, const std::string& contents);

// Read a whole file; throws hs::Error naming the file when it cannot be read.
std::string readFile(const std::string& path);

// mkdir -p; throws hs::Error naming the directory on failure (or if it is not writable).
void makeDirectories(const std::string& dir);

} // namespace hs
