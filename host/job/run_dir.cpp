#include "host/job/run_dir.h"

#include "host/poses/sampler.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/hash.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fcntl.h>
#include <filesystem>
#include <map>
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

// The pose index of a stem written as a run writes it ("%06zu": at least 6 digits, no
// leading zero beyond those), or SIZE_MAX.
size_t indexOfStem(std::string_view stem) {
  if (stem.size() < 6 || stem.size() > 19) return SIZE_MAX;
  for (char c : stem)
    if (c < '0' || c > '9') return SIZE_MAX;
  if (stem.size() > 6 && stem[0] == '0') return SIZE_MAX;
  return size_t(std::strtoull(std::string(stem).c_str(), nullptr, 10));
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

bool RunFiles::owns(const std::string& rel) const {
  if (rel == names.manifest() || rel == names.record() || rel == names.dataset()) return true;
  for (const std::string& f : batch)
    if (rel == f) return true;
  for (const std::string& pattern : per_pose) {
    const size_t at = pattern.find("{pose}");
    if (at == std::string::npos) continue;
    const size_t tail = pattern.size() - at - 6;
    if (rel.size() < at + tail + 6 || rel.compare(0, at, pattern, 0, at) != 0 ||
        rel.compare(rel.size() - tail, tail, pattern, at + 6, tail) != 0)
      continue;
    const size_t index = indexOfStem(std::string_view(rel).substr(at, rel.size() - at - tail));
    if (index != SIZE_MAX && index >= lo && index < hi) return true;
  }
  return false;
}

nlohmann::json runFilesJson(const RunFileList& list) {
  return {{"per_pose", list.per_pose}, {"batch", list.batch}, {"view_keys", list.view_keys}};
}

RunFiles runFilesOf(const std::string& record_text, const RunNames& names) {
  RunFiles files;
  files.names = names;
  const nlohmann::json r = nlohmann::json::parse(record_text, nullptr, false);
  if (r.is_discarded() || !r.is_object()) return files;
  const auto slice = r.find("slice");
  if (slice != r.end() && slice->is_array() && slice->size() == 2 &&
      (*slice)[0].is_number_unsigned() && (*slice)[1].is_number_unsigned()) {
    files.lo = (*slice)[0].get<size_t>();
    files.hi = (*slice)[1].get<size_t>();
  }
  const auto list = r.find("files");
  if (list == r.end() || !list->is_object()) return files;
  auto strings = [&](const char* key, std::vector<std::string>& out) {
    const auto it = list->find(key);
    if (it == list->end() || !it->is_array()) return;
    for (const nlohmann::json& v : *it) {
      if (!v.is_string()) continue;
      std::string name = v.get<std::string>();
      // Never a path leaving the directory.
      if (name.empty() || name[0] == '/' || name.find("..") != std::string::npos) continue;
      const size_t at = name.find("{shard}");
      if (at != std::string::npos) name.replace(at, 7, names.suffix);
      out.push_back(std::move(name));
    }
  };
  strings("per_pose", files.per_pose);
  strings("batch", files.batch);
  const auto keys = list->find("view_keys");
  if (keys != list->end() && keys->is_array())
    for (const nlohmann::json& k : *keys)
      if (k.is_string()) files.view_keys.push_back(k.get<std::string>());
  return files;
}

std::vector<FoundRun> findRuns(const std::string& dir) {
  // name -> run, by its suffix.
  std::map<std::string, FoundRun> runs;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    for (const auto& [stem, ext] : {std::pair<std::string, std::string>{"run", ".json"},
                                    std::pair<std::string, std::string>{"manifest", ".jsonl"}}) {
      if (name.size() < stem.size() + ext.size() || name.compare(0, stem.size(), stem) != 0 ||
          name.compare(name.size() - ext.size(), ext.size(), ext) != 0)
        continue;
      const std::string suffix = name.substr(stem.size(), name.size() - stem.size() - ext.size());
      ShardSpec shard;
      if (!suffix.empty()) {
        // "-shard-IIIII-of-NNNNN"
        if (suffix.size() != 21 || suffix.compare(0, 7, "-shard-") != 0 ||
            suffix.compare(12, 4, "-of-") != 0)
          continue;
        const std::string i = suffix.substr(7, 5), n = suffix.substr(16, 5);
        if ((i + n).find_first_not_of("0123456789") != std::string::npos) continue;
        shard.index = std::stoul(i);
        shard.count = std::stoul(n);
        if (runNames(shard).suffix != suffix) continue; // e.g. shard 3 of 2
      }
      FoundRun& run = runs[suffix];
      run.shard = shard;
      run.names.suffix = suffix;
      if (stem == "run") {
        run.record = entry.is_regular_file(ec);
        if (run.record) run.record_text = readFile(entry.path().string());
      } else {
        run.manifest = true;
      }
    }
  }
  std::vector<FoundRun> out;
  for (auto& [suffix, run] : runs)
    if (run.record || run.manifest) out.push_back(std::move(run));
  return out;
}

nlohmann::json runIdentity(nlohmann::json record) {
  if (record.is_object()) {
    record.erase("shard");
    record.erase("slice");
  }
  return record;
}

size_t forEachLine(const std::string& path, const std::function<bool(std::string_view)>& fn) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw Error(path + ": cannot read: " + std::strerror(errno));
  std::string line; // the current line's start, carried over pieces
  std::vector<char> buf(size_t(1) << 16);
  size_t accepted = 0;
  for (size_t n; (n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0;) {
    size_t pos = 0;
    while (pos < n) {
      const char* nl = static_cast<const char*>(std::memchr(buf.data() + pos, '\n', n - pos));
      if (!nl) {
        line.append(buf.data() + pos, n - pos);
        break;
      }
      const size_t end = size_t(nl - buf.data());
      std::string_view view;
      if (line.empty()) {
        view = std::string_view(buf.data() + pos, end - pos);
      } else {
        line.append(buf.data() + pos, end - pos);
        view = line;
      }
      if (!fn(view)) return accepted;
      accepted += view.size() + 1;
      line.clear();
      pos = end + 1;
    }
  }
  if (std::ferror(f.get())) throw Error(path + ": cannot read: " + std::strerror(errno));
  return accepted;
}

PriorRun inspectPriorRun(const std::string& dir, const RunNames& names, size_t first) {
  PriorRun prior;
  const std::string record = dir + "/" + names.record(), manifest = dir + "/" + names.manifest();
  std::error_code ec;
  prior.record = fs::is_regular_file(record, ec);
  prior.manifest = fs::exists(manifest, ec);
  if (prior.record) prior.record_text = readFile(record);
  if (!prior.manifest) return prior;
  prior.complete_bytes = forEachLine(manifest, [&](std::string_view line) {
    const nlohmann::json rec = nlohmann::json::parse(line, nullptr, false);
    if (rec.is_discarded() || !rec.is_object() || !rec.contains("index") ||
        !rec["index"].is_number_unsigned() || rec["index"].get<size_t>() != first + prior.complete)
      return false;
    if (rec.contains("draws") && rec["draws"].is_number_unsigned()) {
      const size_t draws = rec["draws"].get<size_t>();
      const bool unresolved = rec.value("unresolved", false);
      prior.rejected_draws += rejectedDraws(draws, unresolved);
      prior.unresolved += unresolved;
    }
    ++prior.complete;
    return true;
  });
  return prior;
}

std::vector<std::string> listedFiles(const nlohmann::json& rec,
                                     const std::vector<std::string>& view_keys) {
  std::vector<std::string> out;
  if (!rec.is_object()) return out;
  auto add = [&](const nlohmann::json& v) {
    if (!v.is_string()) return;
    const std::string rel = v.get<std::string>();
    // Listed per-pose files live in the pose folders (batch files are listed by their bare
    // names, and are the record's); never anything outside the directory.
    if (rel.empty() || rel[0] == '/' || rel.find("..") != std::string::npos ||
        rel.find('/') == std::string::npos)
      return;
    out.push_back(rel);
  };
  const auto files = rec.find("files");
  if (files != rec.end() && files->is_object())
    for (const auto& [key, value] : files->items()) add(value);
  const auto views = rec.find("views");
  if (views != rec.end() && views->is_array())
    for (const nlohmann::json& view : *views)
      if (view.is_object())
        for (const std::string& key : view_keys)
          if (view.contains(key)) add(view[key]);
  return out;
}

namespace {

// The folders a run's files are in ("" for the directory itself).
std::vector<std::string> foldersOf(const RunFiles& run) {
  std::vector<std::string> folders = {""};
  for (const std::vector<std::string>* list : {&run.per_pose, &run.batch})
    for (const std::string& name : *list) {
      const size_t slash = name.rfind('/', name.find("{pose}"));
      const std::string folder = slash == std::string::npos ? "" : name.substr(0, slash);
      if (std::find(folders.begin(), folders.end(), folder) == folders.end())
        folders.push_back(folder);
    }
  return folders;
}

// Removes the run's files (or only their temporaries); returns how many.
size_t sweep(const std::string& dir, const RunFiles& run, bool temporaries_only) {
  size_t removed = 0;
  std::error_code ec;
  for (const std::string& folder : foldersOf(run)) {
    const fs::path path = folder.empty() ? fs::path(dir) : fs::path(dir) / folder;
    if (!fs::is_directory(path, ec)) continue;
    std::vector<fs::path> doomed;
    for (const auto& entry : fs::directory_iterator(path, ec)) {
      const std::string name = entry.path().filename().string();
      std::string target;
      const bool temporary = isTemporary(name, &target);
      if (temporaries_only && !temporary) continue;
      const std::string rel = (folder.empty() ? "" : folder + "/") + (temporary ? target : name);
      if (run.owns(rel) && entry.is_regular_file(ec)) doomed.push_back(entry.path());
    }
    for (const fs::path& p : doomed) removeFile(p);
    removed += doomed.size();
  }
  return removed;
}

} // namespace

void removeRunOutputs(const std::string& dir, const RunFiles& run) {
  std::error_code ec;
  // The files the old manifest lists (whatever their names).
  const std::string manifest = dir + "/" + run.names.manifest();
  if (fs::is_regular_file(manifest, ec))
    forEachLine(manifest, [&](std::string_view line) {
      const nlohmann::json rec = nlohmann::json::parse(line, nullptr, false);
      for (const std::string& rel : listedFiles(rec, run.view_keys))
        removeFile(fs::path(dir) / rel);
      return true;
    });
  // The files the record names: per-pose files of its poses, listed or not (a chunk cut
  // short), its batch and bookkeeping files, and their temporaries.
  sweep(dir, run, false);
}

size_t removeStaleTemporaries(const std::string& dir, const RunFiles& run) {
  return sweep(dir, run, true);
}

namespace {

void differences(const nlohmann::json& a, const nlohmann::json& b, const std::string& path,
                 std::string& out) {
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : b.items()) {
      const std::string name = path.empty() ? key : path + "." + key;
      const auto it = a.find(key);
      if (it == a.end())
        out += "  " + name + ": (none) -> " + value.dump() + "\n";
      else
        differences(*it, value, name, out);
    }
    for (const auto& [key, value] : a.items())
      if (!b.contains(key))
        out +=
            "  " + (path.empty() ? key : path + "." + key) + ": " + value.dump() + " -> (none)\n";
    return;
  }
  if (a != b) out += "  " + path + ": " + a.dump() + " -> " + b.dump() + "\n";
}

} // namespace

std::string recordDifference(const std::string& old_record, const std::string& new_record) {
  const nlohmann::json a = nlohmann::json::parse(old_record, nullptr, false),
                       b = nlohmann::json::parse(new_record, nullptr, false);
  if (a.is_discarded() || !a.is_object()) return "the old run record is not a JSON object";
  std::string out;
  differences(a, b, "", out);
  return out;
}

std::vector<FoundRun> RunDirectory::otherRuns(const std::string& record, bool sharded, size_t count,
                                              bool overwrite) const {
  std::vector<FoundRun> others;
  std::error_code ec;
  if (!fs::is_directory(dir_, ec)) return others;
  const nlohmann::json identity = runIdentity(nlohmann::json::parse(record));
  for (FoundRun& found : findRuns(dir_)) {
    if (found.names.suffix == own_.names.suffix) continue; // this run's names: the prior run
    const bool sibling =
        found.record && sharded && found.shard.count == count &&
        runIdentity(nlohmann::json::parse(found.record_text, nullptr, false)) == identity;
    if (!sibling) others.push_back(std::move(found));
  }
  if (!others.empty() && !overwrite) {
    const FoundRun& other = others[0];
    throw Error(dir_ + ": holds the outputs of another run (" +
                (other.record ? other.names.record() : other.names.manifest()) +
                (others.size() > 1 ? " and " + std::to_string(others.size() - 1) + " more" : "") +
                "); --overwrite replaces them");
  }
  return others;
}

RunDirectory::RunDirectory(const std::string& dir, const ShardSpec& shard,
                           const std::string& record, Claim claim, std::FILE* notes)
    : dir_(dir), own_(runFilesOf(record, runNames(shard))) {
  const RunNames& names = own_.names;
  const bool overwrite = claim == Claim::kOverwrite;
  otherRuns(record, shard.sharded(), shard.count, overwrite); // refused before the lock
  makeDirectories(dir_);
  lock_ = std::make_unique<RunLock>(dir_, names.lock());
  const std::vector<FoundRun> others = otherRuns(record, shard.sharded(), shard.count, overwrite);
  {
    // Every path that can be checked before the first write (a directory named like the
    // manifest, a file named like a folder).
    std::vector<std::string> files = {names.manifest(), names.record(), names.dataset()};
    std::vector<std::string> folders;
    for (const std::string& f : own_.batch)
      (f.find('/') == std::string::npos ? files : folders).push_back(f);
    for (std::string& f : folders) f.resize(f.rfind('/'));
    for (const std::string& p : own_.per_pose)
      if (p.find('/') != std::string::npos) folders.push_back(p.substr(0, p.rfind('/')));
    checkOutputPaths(dir_, files, folders);
  }
  for (const FoundRun& other : others) {
    RunLock other_lock(dir_, other.names.lock()); // not while it runs
    removeRunOutputs(dir_, runFilesOf(other.record_text, other.names));
    std::remove((dir_ + "/" + other.names.lock()).c_str()); // its lock, held here
  }
  prior_ = inspectPriorRun(dir_, names, own_.lo);
  if (prior_.any() && claim == Claim::kResume) {
    if (!prior_.record)
      throw Error(dir_ + ": --resume: no run record (" + names.record() +
                  ") beside the manifest: not a run that can be resumed");
    const std::string diff = recordDifference(prior_.record_text, record);
    if (!diff.empty())
      throw Error(dir_ + ": --resume: this command is not the run the directory holds (" +
                  names.record() + "):\n" + diff + "run the same command, or --overwrite");
    resumed_ = std::min(prior_.complete, own_.hi - own_.lo);
  } else if (prior_.any() && overwrite) {
    // Exactly the old run's files: what its manifest lists and its record names.
    removeRunOutputs(dir_, runFilesOf(prior_.record_text, names));
  } else if (prior_.any()) {
    throw Error(dir_ + ": holds the outputs of another run (" +
                (prior_.manifest
                     ? names.manifest() + " lists " + std::to_string(prior_.complete) + " poses"
                     : names.record()) +
                "); --overwrite replaces them, --resume continues that run");
  }
  const size_t stale = removeStaleTemporaries(dir_, own_);
  if (notes && stale)
    std::fprintf(notes, "handsynth: removed %zu temporary files of a killed run\n", stale);
  if (resumed_ == 0) writeFileAtomic(dir_ + "/" + names.record(), record);
  if (notes && resumed_ > 0)
    std::fprintf(notes, "handsynth: resuming after %zu complete poses of %zu\n", resumed_,
                 own_.hi - own_.lo);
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
