#include "host/util/file_util.h"

#include "host/util/error.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <vector>

namespace hs {

namespace {

// Process-wide, so two AtomicFiles for the same path (threads included) get distinct temporaries.
std::atomic<unsigned long> temp_counter{0};

[[noreturn]] void writeFailed(const std::string& path, int err) {
  throw Error(path + ": write failed: " + std::strerror(err));
}

} // namespace

AtomicFile::AtomicFile(std::string path, bool sync) : path_(std::move(path)), sync_(sync) {
  // O_EXCL: never truncate a file we did not create (a stale temporary from a reused pid).
  const std::string prefix = path_ + ".tmp." + std::to_string(long(getpid())) + ".";
  for (int attempt = 0;; ++attempt) {
    std::string candidate = prefix + std::to_string(temp_counter.fetch_add(1));
    int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd < 0) {
      if (errno == EEXIST && attempt < 100) continue;
      writeFailed(path_, errno);
    }
    temp_path_ = std::move(candidate);
    file_ = ::fdopen(fd, "wb");
    if (!file_) {
      int err = errno;
      ::close(fd);
      ::unlink(temp_path_.c_str());
      temp_path_.clear();
      writeFailed(path_, err);
    }
    return;
  }
}

AtomicFile::~AtomicFile() {
  if (file_) std::fclose(file_);
  if (!committed_ && !temp_path_.empty()) ::unlink(temp_path_.c_str());
}

void AtomicFile::write(const void* data, size_t size) {
  if (failed_) throw Error(path_ + ": write failed: an earlier write failed");
  if (committed_ || !file_) throw Error(path_ + ": write failed: file already closed");
  if (size == 0) return;
  errno = 0;
  if (std::fwrite(data, 1, size, file_) != size) {
    failed_ = true;
    writeFailed(path_, errno ? errno : EIO);
  }
}

void AtomicFile::rewriteAt(size_t offset, const void* data, size_t size) {
  if (failed_) throw Error(path_ + ": write failed: an earlier write failed");
  if (committed_ || !file_) throw Error(path_ + ": write failed: file already closed");
  errno = 0;
  if (std::fseek(file_, long(offset), SEEK_SET) != 0 ||
      (size > 0 && std::fwrite(data, 1, size, file_) != size) ||
      std::fseek(file_, 0, SEEK_END) != 0) {
    failed_ = true;
    writeFailed(path_, errno ? errno : EIO);
  }
}

namespace {

std::atomic<bool> g_fsync_every_file{false};

// fsync of the directory holding `path` (a rename is durable once its directory is).
void syncDirectoryOf(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) writeFailed(dir, errno);
  const int err = ::fsync(fd) == 0 ? 0 : errno;
  ::close(fd);
  if (err && err != EINVAL) writeFailed(dir, err); // EINVAL: a file system without directory sync
}

} // namespace

void setFsyncEveryFile(bool on) {
  g_fsync_every_file = on;
}

void AtomicFile::finish() {
  if (committed_ || finished_) return;
  // A file that saw any error is never renamed into place (the destructor removes it).
  if (failed_) throw Error(path_ + ": not written: an earlier write failed");
  if (!file_) throw Error(path_ + ": write failed: file already closed");
  // Buffered data reaches the kernel only here: a full disk usually shows up in fflush/fclose.
  failed_ = true; // until flushed, synced and closed
  errno = 0;
  if (std::fflush(file_) != 0) writeFailed(path_, errno ? errno : EIO);
  const bool sync = sync_ || g_fsync_every_file;
  if (sync && ::fsync(::fileno(file_)) != 0) writeFailed(path_, errno);
  std::FILE* f = file_;
  file_ = nullptr; // fclose releases the stream even when it fails
  errno = 0;
  if (std::fclose(f) != 0) writeFailed(path_, errno ? errno : EIO);
  failed_ = false;
  finished_ = true;
}

void AtomicFile::commit() {
  if (committed_) return;
  if (failed_) throw Error(path_ + ": not written: an earlier write failed");
  finish();
  failed_ = true; // until the rename succeeds
  if (std::rename(temp_path_.c_str(), path_.c_str()) != 0) writeFailed(path_, errno);
  temp_path_.clear();
  if (g_fsync_every_file) syncDirectoryOf(path_);
  failed_ = false;
  committed_ = true;
}

void commitTogether(AtomicFile& first, AtomicFile& second) {
  if (first.committed_ || second.committed_)
    throw Error(first.path_ + ", " + second.path_ + ": commitTogether after a commit");
  if (first.failed_) throw Error(first.path_ + ": not written: an earlier write failed");
  if (second.failed_) throw Error(second.path_ + ": not written: an earlier write failed");
  first.finish();
  second.finish();
  // The file `first` replaces, kept until `second` is in place (a temporary's name, so a run
  // killed right here leaves what the next run into the directory removes).
  const std::string prefix = first.path_ + ".tmp." + std::to_string(long(getpid())) + ".";
  std::string backup;
  bool had_old = true; // until link() says there is none
  for (int attempt = 0; attempt < 100; ++attempt) {
    std::string candidate = prefix + std::to_string(temp_counter.fetch_add(1));
    if (::link(first.path_.c_str(), candidate.c_str()) == 0) {
      backup = std::move(candidate);
      break;
    }
    if (errno == ENOENT) had_old = false;
    if (errno != EEXIST) break; // no old file, or none kept (a file system without links)
  }
  if (std::rename(first.temp_path_.c_str(), first.path_.c_str()) != 0) {
    const int err = errno;
    if (!backup.empty()) ::unlink(backup.c_str());
    first.failed_ = true;
    writeFailed(first.path_, err);
  }
  first.temp_path_.clear();
  first.committed_ = true;
  if (std::rename(second.temp_path_.c_str(), second.path_.c_str()) != 0) {
    const int err = errno;
    // Undo `first`: the old file back under its name (atomically), or the new one removed
    // when there was none. (An old one that could not be kept is gone: said so.)
    const bool undone = !backup.empty() ? std::rename(backup.c_str(), first.path_.c_str()) == 0
                        : !had_old      ? ::unlink(first.path_.c_str()) == 0
                                        : false;
    second.failed_ = true;
    throw Error(second.path_ + ": write failed: " + std::strerror(err) + "; " + first.path_ +
                (undone ? " left as it was before" : " could not be put back"));
  }
  second.temp_path_.clear();
  second.committed_ = true;
  if (!backup.empty()) ::unlink(backup.c_str());
  if (g_fsync_every_file) {
    syncDirectoryOf(first.path_);
    syncDirectoryOf(second.path_);
  }
}

AppendFile::AppendFile(std::string path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) writeFailed(path_, errno);
}

AppendFile::AppendFile(std::string path, size_t keep) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd_ < 0) writeFailed(path_, errno);
  struct stat st;
  if (::fstat(fd_, &st) != 0) writeFailed(path_, errno);
  if (size_t(st.st_size) < keep)
    throw Error(path_ + ": shorter (" + std::to_string(st.st_size) + " bytes) than the " +
                std::to_string(keep) + " bytes to keep");
  if (::ftruncate(fd_, off_t(keep)) != 0) writeFailed(path_, errno);
  size_ = keep;
}

AppendFile::~AppendFile() {
  if (fd_ >= 0) ::close(fd_);
}

namespace {

// pwrite until done; returns 0 or the errno of the failure (ENOSPC for a short write).
int writeFully(int fd, size_t offset, const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    ssize_t n = ::pwrite(fd, p, size, off_t(offset));
    if (n < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    if (n == 0) return ENOSPC;
    p += n;
    offset += size_t(n);
    size -= size_t(n);
  }
  return 0;
}

} // namespace

void AppendFile::append(const void* data, size_t size) {
  if (fd_ < 0) throw Error(path_ + ": write failed: file already closed");
  if (int err = writeFully(fd_, size_, data, size)) {
    // Cut back to the last complete record, so the file never ends in a partial one.
    // (If even that fails, the write error below is still what is reported.)
    [[maybe_unused]] int cut = ::ftruncate(fd_, off_t(size_));
    writeFailed(path_, err);
  }
  size_ += size;
}

void AppendFile::writeAt(size_t offset, const void* data, size_t size) {
  if (fd_ < 0) throw Error(path_ + ": write failed: file already closed");
  if (offset + size > size_) throw Error(path_ + ": write failed: rewrite past the end");
  if (int err = writeFully(fd_, offset, data, size)) writeFailed(path_, err);
}

void AppendFile::close() {
  if (fd_ < 0) return;
  int fd = fd_;
  fd_ = -1;
  // The manifest and the batch arrays are few and list everything: always on disk at the end.
  if (::fsync(fd) != 0) {
    const int err = errno;
    ::close(fd);
    writeFailed(path_, err);
  }
  if (::close(fd) != 0) writeFailed(path_, errno);
}

void copyFileBytes(const std::string& path, unsigned long long offset, unsigned long long size,
                   AtomicFile& to) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw Error(path + ": cannot read: " + std::strerror(errno));
  if (std::fseek(f.get(), long(offset), SEEK_SET) != 0)
    throw Error(path + ": cannot seek: " + std::strerror(errno));
  std::vector<char> buf(size_t(1) << 20);
  while (size > 0) {
    const size_t want = size_t(std::min<unsigned long long>(size, buf.size()));
    if (std::fread(buf.data(), 1, want, f.get()) != want) throw Error(path + ": truncated");
    to.write(buf.data(), want);
    size -= want;
  }
}

void writeFileAtomic(const std::string& path, const std::string& contents) {
  AtomicFile file(path, /*sync=*/true);
  file.write(contents);
  file.commit();
}

unsigned long long fileSizeOrZero(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? static_cast<unsigned long long>(st.st_size) : 0;
}

std::string readFile(const std::string& path) {
  auto cannotRead = [&](int err) {
    return Error(path + ": cannot read: " + std::strerror(err ? err : EIO));
  };
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw cannotRead(errno);
  std::string contents;
  struct stat st;
  if (::fstat(::fileno(f.get()), &st) == 0 && S_ISREG(st.st_mode) && st.st_size > 0)
    contents.reserve(size_t(st.st_size));
  char buffer[1 << 16];
  for (;;) {
    errno = 0;
    size_t n = std::fread(buffer, 1, sizeof buffer, f.get());
    contents.append(buffer, n);
    if (n < sizeof buffer) {
      if (std::ferror(f.get())) throw cannotRead(errno); // a directory: EISDIR here, not at fopen
      break;
    }
  }
  return contents;
}

void makeDirectories(const std::string& dir) {
  if (dir.empty()) throw Error("output directory: empty path");
  const std::string& target = dir;
  // Create each prefix in turn; EEXIST is fine as long as it is a directory.
  for (size_t pos = 0; pos != std::string::npos;) {
    pos = target.find('/', pos + 1);
    std::string prefix = target.substr(0, pos);
    if (prefix.empty() || prefix.back() == '/') continue; // leading or doubled slash
    if (::mkdir(prefix.c_str(), 0777) == 0) continue;
    int err = errno;
    struct stat st;
    if (err == EEXIST && ::stat(prefix.c_str(), &st) == 0) {
      if (S_ISDIR(st.st_mode)) continue;
      err = ENOTDIR;
    }
    std::string where = prefix == target ? "" : " ('" + prefix + "')";
    throw Error(target + ": cannot create directory" + where + ": " + std::strerror(err));
  }
  if (::access(target.c_str(), W_OK) != 0)
    throw Error(target + ": directory is not writable: " + std::strerror(errno));
}

} // namespace hs
