// handsynth: output files that appear whole or not at all.
#pragma once

#include <cstddef>
#include <cstdio>
#include <memory>
#include <string>

namespace hs {

// A FILE* that closes itself (read-side use; writers go through AtomicFile, whose close is
// checked).
struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using FilePtr = std::unique_ptr<std::FILE, FileCloser>;

// Writes to a temporary file beside `path` and renames it into place on commit(). If the
// object is destroyed without commit() (an exception, a failed write), the temporary is
// removed and any existing file at `path` is left as it was. Every failed write, flush or
// close throws hs::Error naming `path` (a full disk included), and once any of them failed
// commit() throws too: a file whose write failed is never renamed into place.
class AtomicFile {
public:
  // sync: fsync the data before the rename (records); every file is synced, and its directory
  // after the rename, when setFsyncEveryFile(true).
  explicit AtomicFile(std::string path, bool sync = false);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void write(const void* data, size_t size);
  void write(const std::string& text) { write(text.data(), text.size()); }
  // Overwrite bytes already written at `offset` (e.g. a header whose counts are known only at
  // the end), then continue appending at the end.
  void rewriteAt(size_t offset, const void* data, size_t size);
  // Everything commit() does but the rename: flush, fsync (as for commit) and close, each
  // checked (a full disk shows up here). No write after it; commit() then only renames.
  void finish();
  void commit();
  const std::string& path() const { return path_; }
  // The temporary's name (empty once committed or when the constructor failed).
  const std::string& tempPath() const { return temp_path_; }

private:
  friend void commitTogether(AtomicFile& first, AtomicFile& second);
  std::string path_, temp_path_;
  std::FILE* file_ = nullptr;
  bool finished_ = false;
  bool committed_ = false;
  bool failed_ = false;
  bool sync_ = false;
};

// Commits two files in one directory or neither: a file and the record that describes it.
// Both are finished first, so every write error comes before any rename; then `first` is
// renamed into place, the file it replaces kept as a hard link under a temporary name, then
// `second`. If the second rename fails, `first` is undone (the old file put back, or the new one
// removed when there was none) and hs::Error names `second`: nothing that existed before is lost.
// What no program can prevent: a process killed between the two renames (microseconds) leaves
// `first` new and `second` as it was, plus that hard link (a temporary, `<first>.tmp.PID.N`);
// and on a file system without hard links an old `first` cannot be put back.
void commitTogether(AtomicFile& first, AtomicFile& second);

// Appends bytes [offset, offset + size) of the file at `path` to `to`, in pieces. Throws
// hs::Error naming the file when it cannot be read or is shorter.
void copyFileBytes(const std::string& path, unsigned long long offset, unsigned long long size,
                   AtomicFile& to);

// Durability (docs/conventions.md "Outputs"): per-pose files are renamed into place without fsync
// by default (a power cut may lose the last seconds of them; the manifest then lists files that a
// resumed run writes again only if they are past its last record), while the manifest and batch
// arrays are fsynced when closed and the run and dataset records before their rename. With
// setFsyncEveryFile(true) (`generate --fsync`) every file is fsynced before its rename and its
// directory after it: slower, but what the manifest lists survives a power cut.
void setFsyncEveryFile(bool on);

// A file written in place under its final name, in whole records, for outputs that must be
// readable while a run goes on and after it stops (the manifest, the batched .npy arrays):
// each append() is one pwrite loop, nothing buffered in the process, so what an append wrote
// is in the file when it returns; a failed or short write cuts the file back to its length
// before that append and throws hs::Error naming it. What no program can prevent: a process
// killed (SIGKILL, power cut) in the middle of an append leaves that append torn (Linux stops
// a write to a regular file between pages), so readers treat bytes after the last record
// separator as not written. The constructor creates the file (truncating an old one).
class AppendFile {
public:
  explicit AppendFile(std::string path);
  // Continues an existing file after its first `keep` bytes (cutting off the rest): a resumed
  // run's manifest and batch arrays. Throws hs::Error naming it when it is missing or shorter.
  AppendFile(std::string path, size_t keep);
  ~AppendFile();
  AppendFile(const AppendFile&) = delete;
  AppendFile& operator=(const AppendFile&) = delete;

  void append(const void* data, size_t size);
  void append(const std::string& text) { append(text.data(), text.size()); }
  // Overwrite bytes already written at `offset` (a header whose counts grow per chunk).
  void writeAt(size_t offset, const void* data, size_t size);
  // Close, checking for errors (a full disk can show up here); the destructor closes silently.
  void close();
  size_t size() const { return size_; }
  const std::string& path() const { return path_; }

private:
  std::string path_;
  int fd_ = -1;
  size_t size_ = 0;
};

// Write a whole file atomically.
void writeFileAtomic(const std::string& path, const std::string& contents);

// Size of a file in bytes, 0 when it cannot be stat'ed (for summaries, never for checks).
unsigned long long fileSizeOrZero(const std::string& path);

// Read a whole file; throws hs::Error naming the file when it cannot be read.
std::string readFile(const std::string& path);

// mkdir -p; throws hs::Error naming the directory on failure (or if it is not writable).
void makeDirectories(const std::string& dir);

} // namespace hs
