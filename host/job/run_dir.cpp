#include "host/job/run_dir.h"

#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/hash.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <filesystem>
#include <string_view>
#include <sys/file.h>
#include <system_error>
#include <unistd.h>
#include <vector>

namespace hs {

namespace fs = std::filesystem;

namespace {

// Decimal digits only: strtoull alone would also take leading blanks (" 1") and a sign.
size_t parseIndex(const std::string& text, const std::string& what) {
  errno = 0;
  const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || errno)
    throw Error(what + ": '" + text + "' is not a non-negative integer");
  return size_t(v);
}

// The folders per-pose files go into (host/sinks).
const char* const kPoseFolders[] = {"meshes", "maps", "geometry", "previews", "controlnets"};

// The pose index a per-pose file's name starts with (at least 6 digits), or SIZE_MAX.
size_t indexOfName(const std::string& name) {
  size_t digits = 0;
  while (digits < name.size() && name[digits] >= '0' && name[digits] <= '9') ++digits;
  if (digits < 6 || digits > 18) return SIZE_MAX;
  return size_t(std::strtoull(name.substr(0, digits).c_str(), nullptr, 10));
}

bool isTemporary(const std::string& name, std::string* target) {
  const size_t at = name.rfind(".tmp.");
  if (at == std::string::npos) return false;
  // <target>.tmp.<pid>.<n> (host/util/file_util.cpp AtomicFile)
  const std::string rest = name.substr(at + 5);
  const size_t dot = rest.find('.');
  if (dot == std::string::npos || dot == 0 || dot + 1 == rest.size()) return false;
  for (size_t i = 0; i < rest.size(); ++i)
    if (i != dot && (rest[i] < '0' || rest[i] > '9')) return false;
  if (target) *target = name.substr(0, at);
  return true;
}

void removeFile(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
  if (ec) throw Error(p.string() + ": cannot remove: " + ec.message());
}

// This run's batch and bookkeeping files (not its lock).
std::vector<std::string> batchFiles(const RunNames& names) {
  return {names.manifest(),          names.record(),          names.dataset(),
          names.batch("vertices"),   names.batch("normals"),  names.batch("faces"),
          names.batch("faces_left"), names.batch("part_ids"), names.contactSheet()};
}

} // namespace

ShardSpec parseShard(const std::string& text) {
  ShardSpec s;
  if (text == "slurm") {
    auto env = [](const char* name) -> std::string {
      const char* v = std::getenv(name);
      if (!v || !*v)
        throw Error(std::string("--shard slurm: ") + name +
                    " is not set (run it as a task of an sbatch --array job)");
      return v;
    };
    const size_t id = parseIndex(env("SLURM_ARRAY_TASK_ID"), "SLURM_ARRAY_TASK_ID");
    const char* min_text = std::getenv("SLURM_ARRAY_TASK_MIN");
    const size_t min =
        min_text && *min_text ? parseIndex(min_text, "SLURM_ARRAY_TASK_MIN") : size_t(0);
    s.count = parseIndex(env("SLURM_ARRAY_TASK_COUNT"), "SLURM_ARRAY_TASK_COUNT");
    if (id < min) throw Error("--shard slurm: SLURM_ARRAY_TASK_ID below SLURM_ARRAY_TASK_MIN");
    s.index = id - min;
  } else {
    const size_t slash = text.find('/');
    if (slash == std::string::npos)
      throw Error("--shard: '" + text + "': expected I/N (0 <= I < N) or 'slurm'");
    s.index = parseIndex(text.substr(0, slash), "--shard");
    s.count = parseIndex(text.substr(slash + 1), "--shard");
  }
  if (s.count < 1 || s.count > 100000 || s.index >= s.count)
    throw Error("--shard: shard " + std::to_string(s.index) + " of " + std::to_string(s.count) +
                ": expected 0 <= I < N <= 100000");
  return s;
}

RunNames runNames(const ShardSpec& shard) {
  RunNames names;
  if (!shard.sharded()) return names;
  char buf[64];
  std::snprintf(buf, sizeof buf, "-shard-%05zu-of-%05zu", shard.index, shard.count);
  names.suffix = buf;
  return names;
}

RunLock::RunLock(const std::string& dir, const std::string& name) {
  const std::string path = dir + "/" + name;
  fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw Error(path + ": cannot open the lock file: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char holder[256] = {};
    const ssize_t n = ::pread(fd_, holder, sizeof holder - 1, 0);
    ::close(fd_);
    fd_ = -1;
    if (err != EWOULDBLOCK) throw Error(path + ": cannot lock: " + std::strerror(err));
    std::string who = n > 0 ? std::string(holder, size_t(n)) : std::string("unknown");
    while (!who.empty() && (who.back() == '\n' || who.back() == '\0')) who.pop_back();
    throw Error(dir + ": another handsynth run holds " + path + " (" + who +
                "); one writer per output directory");
  }
  char host[128] = {};
  ::gethostname(host, sizeof host - 1);
  char when[64] = {};
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
  const std::string who =
      "pid " + std::to_string(long(::getpid())) + " on " + host + " since " + when + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t w = ::pwrite(fd_, who.data(), who.size(), 0);
    (void)w; // the holder's note is for messages only
  }
}

RunLock::~RunLock() {
  // The file stays (removing it would race with a run opening it), emptied of the holder's
  // note; closing releases the lock.
  if (fd_ < 0) return;
  [[maybe_unused]] const int cut = ::ftruncate(fd_, 0);
  ::close(fd_);
}

PriorRun inspectPriorRun(const std::string& dir, const RunNames& names, size_t first) {
  PriorRun prior;
  const std::string record = dir + "/" + names.record(), manifest = dir + "/" + names.manifest();
  std::error_code ec;
  prior.record = fs::is_regular_file(record, ec);
  prior.manifest = fs::exists(manifest, ec);
  if (prior.record) prior.record_text = readFile(record);
  if (!prior.manifest) return prior;
  const std::string text = readFile(manifest);
  size_t pos = 0;
  while (pos < text.size()) {
    const size_t nl = text.find('\n', pos);
    if (nl == std::string::npos) break; // a torn last line
    const nlohmann::json rec =
        nlohmann::json::parse(std::string_view(text).substr(pos, nl - pos), nullptr, false);
    if (rec.is_discarded() || !rec.is_object() || !rec.contains("index") ||
        !rec["index"].is_number_unsigned() || rec["index"].get<size_t>() != first + prior.complete)
      break;
    if (rec.contains("draws") && rec["draws"].is_number_unsigned()) {
      const size_t draws = rec["draws"].get<size_t>();
      const bool unresolved = rec.value("unresolved", false);
      prior.rejected_draws += draws - (unresolved || draws == 0 ? 0 : 1);
      prior.unresolved += unresolved;
    }
    ++prior.complete;
    pos = nl + 1;
    prior.complete_bytes = pos;
  }
  return prior;
}

void removeRunOutputs(const std::string& dir, const RunNames& names, size_t lo, size_t hi) {
  // The files the old manifest lists (whatever their names).
  const std::string manifest = dir + "/" + names.manifest();
  std::error_code ec;
  if (fs::is_regular_file(manifest, ec)) {
    const std::string text = readFile(manifest);
    size_t pos = 0;
    while (pos < text.size()) {
      size_t nl = text.find('\n', pos);
      if (nl == std::string::npos) nl = text.size();
      const nlohmann::json rec =
          nlohmann::json::parse(std::string_view(text).substr(pos, nl - pos), nullptr, false);
      pos = nl + 1;
      if (rec.is_discarded() || !rec.is_object()) continue;
      auto drop = [&](const nlohmann::json& v) {
        if (!v.is_string()) return;
        const std::string rel = v.get<std::string>();
        // Listed per-pose files live in the pose folders; never anything outside `dir`.
        if (rel.empty() || rel[0] == '/' || rel.find("..") != std::string::npos ||
            rel.find('/') == std::string::npos)
          return;
        removeFile(dir + "/" + rel);
      };
      if (rec.contains("files") && rec["files"].is_object())
        for (const auto& [key, value] : rec["files"].items()) drop(value);
      if (rec.contains("views") && rec["views"].is_array())
        for (const nlohmann::json& view : rec["views"])
          if (view.is_object())
            for (const char* key : {"file", "depth_png16"})
              if (view.contains(key)) drop(view[key]);
    }
  }
  // Per-pose files of this run's poses that no manifest lists (a chunk cut short).
  for (const char* folder : kPoseFolders) {
    const fs::path sub = fs::path(dir) / folder;
    if (!fs::is_directory(sub, ec)) continue;
    for (const auto& entry : fs::directory_iterator(sub, ec)) {
      const std::string name = entry.path().filename().string();
      const size_t index = indexOfName(name);
      if (index >= lo && index < hi && entry.is_regular_file(ec)) removeFile(entry.path());
    }
  }
  for (const std::string& f : batchFiles(names))
    if (fs::exists(fs::path(dir) / f, ec)) removeFile(fs::path(dir) / f);
  removeStaleTemporaries(dir, names, lo, hi);
}

size_t removeStaleTemporaries(const std::string& dir, const RunNames& names, size_t lo, size_t hi) {
  const std::vector<std::string> own = batchFiles(names); // paths relative to dir
  size_t removed = 0;
  std::error_code ec;
  auto sweep = [&](const std::string& folder) { // "" for dir itself
    const fs::path path = folder.empty() ? fs::path(dir) : fs::path(dir) / folder;
    if (!fs::is_directory(path, ec)) return;
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      std::string target;
      const std::string name = entry.path().filename().string();
      if (!isTemporary(name, &target) || !entry.is_regular_file(ec)) continue;
      const std::string rel = folder.empty() ? target : folder + "/" + target;
      const size_t index = indexOfName(target);
      bool mine = !folder.empty() && index >= lo && index < hi;
      for (const std::string& f : own) mine |= f == rel;
      if (!mine) continue; // another shard's, or not ours at all
      removeFile(entry.path());
      ++removed;
    }
  };
  sweep("");
  for (const char* folder : kPoseFolders) sweep(folder);
  return removed;
}

std::string recordDifference(const std::string& old_record, const std::string& new_record) {
  const nlohmann::json a = nlohmann::json::parse(old_record, nullptr, false),
                       b = nlohmann::json::parse(new_record, nullptr, false);
  if (a.is_discarded() || !a.is_object()) return "the old run record is not a JSON object";
  std::string out;
  for (const auto& [key, value] : b.items()) {
    const auto it = a.find(key);
    const std::string was = it == a.end() ? std::string("(none)") : it->dump();
    if (it == a.end() || *it != value)
      out += "  " + key + ": " + was + " -> " + value.dump() + "\n";
  }
  for (const auto& [key, value] : a.items())
    if (!b.contains(key)) out += "  " + key + ": " + value.dump() + " -> (none)\n";
  return out;
}

void checkOutputPaths(const std::string& dir, const std::vector<std::string>& files,
                      const std::vector<std::string>& folders) {
  std::error_code ec;
  for (const std::string& f : files) {
    const fs::path p = fs::path(dir) / f;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (fs::exists(st) && !fs::is_regular_file(st))
      throw Error(p.string() + ": exists and is not a regular file (the run writes it)");
  }
  for (const std::string& f : folders) {
    const fs::path p = fs::path(dir) / f;
    if (fs::exists(p, ec) && !fs::is_directory(p, ec))
      throw Error(p.string() + ": exists and is not a directory (the run writes into it)");
  }
}

uint64_t fileFnv1a64(const std::string& path) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw Error(path + ": cannot read: " + std::strerror(errno));
  std::vector<char> buf(size_t(1) << 20);
  uint64_t h = kFnv1a64Basis;
  for (size_t n; (n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0;)
    h = fnv1a64(buf.data(), n, h);
  if (std::ferror(f.get())) throw Error(path + ": cannot read: " + std::strerror(errno));
  return h;
}

} // namespace hs
