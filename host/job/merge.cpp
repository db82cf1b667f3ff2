#include "host/job/merge.h"

#include "host/job/run_dir.h"
#include "host/job/run_spec.h"
#include "host/job/sample.h"
#include "host/util/error.h"
#include "host/util/file_util.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <system_error>

namespace hs {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Where a merge records that it began (in the merged directory), so that a merge that was
// killed is finished by the next one; removed when the merge is complete.
constexpr const char* kJournal = ".handsynth-merge.json";

struct Shard {
  std::string dir;
  FoundRun found; // its names, shard and record text
  json record;
  RunFiles files;        // what its record names (batch files with its suffix)
  size_t lo = 0, hi = 0; // its slice
  PriorRun state;        // its manifest's complete records
  bool finished = false; // its dataset record exists (written when the shard completed)
  std::string path(const std::string& name) const { return dir + "/" + name; }
};

// Every shard run record in the directories (run-shard-IIIII-of-NNNNN.json).
std::vector<Shard> findShards(const std::vector<std::string>& dirs) {
  std::vector<Shard> shards;
  for (const std::string& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw Error(dir + ": not a directory");
    for (FoundRun& found : findRuns(dir)) {
      if (!found.shard.sharded()) continue;
      if (!found.record)
        throw Error(dir + "/" + found.names.manifest() +
                    ": a shard's manifest without its run record (" + found.names.record() + ")");
      Shard s;
      s.dir = dir;
      s.record = json::parse(found.record_text, nullptr, false);
      auto pair = [&](const char* key) {
        const auto it = s.record.find(key);
        return it != s.record.end() && it->is_array() && it->size() == 2 &&
               (*it)[0].is_number_unsigned() && (*it)[1].is_number_unsigned();
      };
      if (s.record.is_discarded() || !s.record.is_object() || !pair("slice") ||
          !pair("poses_in_run") || !s.record.contains("outputs") ||
          !s.record["outputs"].is_object())
        throw Error(s.path(found.names.record()) + ": not a handsynth shard run record");
      s.lo = s.record["slice"][0].get<size_t>();
      s.hi = s.record["slice"][1].get<size_t>();
      s.files = runFilesOf(found.record_text, found.names);
      s.state = inspectPriorRun(dir, found.names, s.lo);
      s.finished = fs::exists(s.path(found.names.dataset()), ec);
      s.found = std::move(found);
      shards.push_back(std::move(s));
    }
  }
  return shards;
}

// Shards by index; throws naming a duplicated or missing shard or a record of another run.
std::vector<const Shard*> checkOneRun(const std::vector<Shard>& shards) {
  const Shard& first = shards[0];
  const size_t n = first.found.shard.count;
  std::vector<const Shard*> by_index(n, nullptr);
  const json id = runIdentity(first.record);
  const std::string first_path = first.path(first.found.names.record());
  for (const Shard& s : shards) {
    const std::string path = s.path(s.found.names.record());
    if (s.found.shard.count != n)
      throw Error(path + ": shard of " + std::to_string(s.found.shard.count) + ", but " +
                  first_path + " is a shard of " + std::to_string(n));
    if (runIdentity(s.record) != id)
      throw Error(path + ": not the same run as " + first_path + ":\n" +
                  recordDifference(id.dump(), runIdentity(s.record).dump()));
    const size_t i = s.found.shard.index;
    if (by_index[i])
      throw Error("shard " + std::to_string(i) + " of " + std::to_string(n) + " found twice: " +
                  by_index[i]->path(by_index[i]->found.names.record()) + " and " + path);
    by_index[i] = &s;
  }
  for (size_t i = 0; i < n; ++i)
    if (!by_index[i])
      throw Error("shard " + std::to_string(i) + " of " + std::to_string(n) +
                  " is missing (no run-shard-" + runNames({i, n}).suffix.substr(7) +
                  ".json in the directories given)");
  return by_index;
}

std::string incomplete(const Shard& s) {
  return "shard " + std::to_string(s.found.shard.index) + " of " +
         std::to_string(s.found.shard.count) + " in " + s.dir +
         " is incomplete: " + std::to_string(s.state.complete) + " of " +
         std::to_string(s.hi - s.lo) + " poses (first missing: pose " +
         std::to_string(s.lo + s.state.complete) + "); rerun it with --resume";
}

// Calls fn(rel) for every per-pose file the shard's complete manifest records list.
void forEachListedFile(const Shard& s, const std::function<void(const std::string&)>& fn) {
  size_t records = 0;
  forEachLine(s.path(s.found.names.manifest()), [&](std::string_view line) {
    if (records++ == s.state.complete) return false;
    for (const std::string& rel : listedFiles(json::parse(line, nullptr, false), s.files.view_keys))
      fn(rel);
    return true;
  });
}

bool isFile(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

// Moves `rel` from one output directory to another: a rename, or on another file system a
// copy under a temporary name renamed into place, then the original removed (so the target is
// complete or absent, and a repeated move finishes a cut one).
void moveFile(const std::string& from_dir, const std::string& to_dir, const std::string& rel) {
  const fs::path from = fs::path(from_dir) / rel, to = fs::path(to_dir) / rel;
  std::error_code ec;
  fs::create_directories(to.parent_path(), ec);
  fs::rename(from, to, ec);
  if (!ec) return;
  if (ec != std::errc::cross_device_link)
    throw Error(from.string() + ": cannot move to " + to.string() + ": " + ec.message());
  {
    AtomicFile copy(to.string());
    FilePtr in(std::fopen(from.c_str(), "rb"));
    if (!in) throw Error(from.string() + ": cannot read: " + std::strerror(errno));
    std::vector<char> buf(size_t(1) << 20);
    for (size_t n; (n = std::fread(buf.data(), 1, buf.size(), in.get())) > 0;)
      copy.write(buf.data(), n);
    if (std::ferror(in.get()))
      throw Error(from.string() + ": cannot read: " + std::strerror(errno));
    copy.commit();
  }
  fs::remove(from, ec);
  if (ec) throw Error(from.string() + ": cannot remove after copying: " + ec.message());
}

std::string canonical(const std::string& dir) {
  std::error_code ec;
  const fs::path p = fs::weakly_canonical(dir, ec);
  return ec ? dir : p.string();
}

dev_t deviceOf(const std::string& path) {
  struct stat st;
  return ::stat(path.c_str(), &st) == 0 ? st.st_dev : dev_t(0);
}

// Everything a merge needs, checked before anything moves.
struct MergePlan {
  std::vector<const Shard*> order;
  std::vector<ShardOutput> outputs;               // the shards' outputs, in order
  std::vector<std::unique_ptr<OutputSink>> sinks; // the run's, which merge their batch files
  std::string dataset;                            // the merged dataset record
  size_t poses = 0;
};

// Checks every shard completely: each complete and not running (its lock is held by the
// caller), every listed file present (in its shard's directory, or in `out` when `resumed`:
// moved there by the merge that was cut short), none in the way in `out`, every batch array
// whole, and room for the merged files. Throws naming the shard and file; changes nothing.
MergePlan checkShards(const std::vector<const Shard*>& order, const std::string& out,
                      bool resumed) {
  MergePlan plan;
  plan.order = order;
  unsigned long long need = 0;
  const std::string out_canon = canonical(out);
  for (const Shard* s : order) {
    if (s->state.complete != s->hi - s->lo || !s->finished) throw Error(incomplete(*s));
    plan.poses += s->state.complete;
    need += s->state.complete_bytes;
    const bool moves = canonical(s->dir) != out_canon;
    const bool copies = moves && deviceOf(s->dir) != deviceOf(out);
    forEachListedFile(*s, [&](const std::string& rel) {
      const bool here = isFile(fs::path(s->dir) / rel);
      const bool there = moves && isFile(fs::path(out) / rel);
      if (!here && !(resumed && there))
        throw Error(s->path(rel) + ": missing (listed in " + s->path(s->found.names.manifest()) +
                    ")");
      if (here && there && !resumed)
        throw Error(out + "/" + rel + ": exists already, not from this run's shards (" +
                    s->path(rel) + " would replace it)");
      if (here && copies) need += fileSizeOrZero(s->path(rel));
    });
  }
  const Shard& first = *order[0];
  if (!resumed) {
    // The merged run's own files (the single run's names) must not be there already.
    const RunFiles merged = runFilesOf(first.found.record_text, RunNames());
    std::vector<std::string> names = merged.batch;
    names.insert(names.end(), {RunNames().manifest(), RunNames().record(), RunNames().dataset()});
    for (const std::string& name : names)
      if (fs::exists(fs::path(out) / name))
        throw Error(out + "/" + name +
                    ": exists already; the merge writes it (remove it, or "
                    "merge into another directory)");
  }
  // Each output checks its own files (e.g. the batch arrays whole).
  const std::string record_path = first.path(first.found.names.record());
  plan.sinks = makeSinks(outputOptionsOfRecord(first.record, record_path));
  for (const Shard* s : order) {
    plan.outputs.push_back(
        {s->dir, s->found.names, s->lo, s->state.complete, s->state.complete_bytes});
    for (const std::string& f : s->files.batch) need += fileSizeOrZero(s->path(f));
  }
  for (const auto& sink : plan.sinks) sink->checkShards(plan.outputs);
  const std::string dataset_path = first.path(first.found.names.dataset());
  if (first.record.contains("sampler")) {
    size_t rejected = 0, unresolved = 0;
    for (const Shard* s : order)
      rejected += s->state.rejected_draws, unresolved += s->state.unresolved;
    plan.dataset =
        withSamplerTotals(readFile(dataset_path), dataset_path, plan.poses, rejected, unresolved);
  } else {
    plan.dataset = readFile(dataset_path);
  }
  struct statvfs fsinfo;
  if (::statvfs(out.c_str(), &fsinfo) == 0) {
    const unsigned long long free_bytes =
        (unsigned long long)fsinfo.f_bavail * (unsigned long long)fsinfo.f_frsize;
    need += 1 << 20; // the records, and room to spare
    if (free_bytes < need)
      throw Error(out + ": not enough space for the merge: " + std::to_string(need) +
                  " bytes needed, " + std::to_string(free_bytes) + " free");
  }
  return plan;
}

// The shards' files of every pose, into `out` (skipped when already there).
void moveListedFiles(const MergePlan& plan, const std::string& out, size_t& moved) {
  const std::string out_canon = canonical(out);
  for (const Shard* s : plan.order) {
    if (canonical(s->dir) == out_canon) continue;
    forEachListedFile(*s, [&](const std::string& rel) {
      if (!isFile(fs::path(s->dir) / rel)) return; // moved by the merge that was cut short
      moveFile(s->dir, out, rel);
      ++moved;
    });
  }
}

// After a failure: the files moved into `out` go back to their shards.
void moveListedFilesBack(const MergePlan& plan, const std::string& out) {
  const std::string out_canon = canonical(out);
  for (const Shard* s : plan.order) {
    if (canonical(s->dir) == out_canon) continue;
    forEachListedFile(*s, [&](const std::string& rel) {
      if (isFile(fs::path(out) / rel) && !isFile(fs::path(s->dir) / rel))
        moveFile(out, s->dir, rel);
    });
  }
}

// The merged files: the records, then each output's batch files, the manifest last (a merged
// manifest means the rest is in place). `committed` gets every file written.
void writeMerged(const MergePlan& plan, const std::string& out,
                 std::vector<std::string>& committed) {
  const json& rec0 = plan.order[0]->record;
  json run = rec0;
  run["shard"] = {0, 1};
  run["slice"] = {rec0["poses_in_run"][0],
                  rec0["poses_in_run"][0].get<size_t>() + rec0["poses_in_run"][1].get<size_t>()};
  const RunNames whole;
  for (const auto& [name, text] :
       {std::pair<std::string, std::string>{whole.record(), run.dump(1) + "\n"},
        std::pair<std::string, std::string>{whole.dataset(), plan.dataset}}) {
    AtomicFile file(out + "/" + name, /*sync=*/true);
    file.write(text);
    file.commit();
    committed.push_back(file.path());
  }
  for (const auto& sink : plan.sinks) sink->mergeShards(plan.outputs, out, committed);
}

// The shards' own files (manifest, records, batch arrays, lock), once the merge is in place.
void removeShardFiles(const std::vector<std::pair<std::string, std::string>>& shard_files) {
  std::error_code ec;
  for (const auto& [dir, rel] : shard_files) fs::remove(fs::path(dir) / rel, ec);
}

std::vector<std::pair<std::string, std::string>>
shardFiles(const std::vector<const Shard*>& order) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const Shard* s : order) {
    const RunNames& n = s->found.names;
    for (const std::string& f : {n.manifest(), n.record(), n.dataset(), n.lock()})
      out.emplace_back(s->dir, f);
    for (const std::string& f : s->files.batch) out.emplace_back(s->dir, f);
  }
  return out;
}

} // namespace

MergeReport runMerge(const std::vector<std::string>& dirs, const std::string& out_arg,
                     std::FILE* log) {
  if (dirs.empty()) throw Error("merge: give the shards' output directories");
  const std::string out = out_arg.empty() ? dirs[0] : out_arg;
  std::vector<std::string> given;
  for (const std::string& d : dirs) given.push_back(canonical(d));
  const std::string journal_path = out + "/" + kJournal;
  std::error_code ec;
  MergeReport report;

  // A merge that was cut short here: finish it (the same directories), or its clean-up.
  bool resumed = false;
  if (isFile(journal_path)) {
    const json j = json::parse(readFile(journal_path), nullptr, false);
    std::vector<std::string> before;
    if (j.is_object() && j.contains("dirs") && j["dirs"].is_array())
      for (const json& d : j["dirs"])
        if (d.is_string()) before.push_back(d.get<std::string>());
    if (before != given)
      throw Error(journal_path +
                  ": a merge of other directories was cut short here; run it "
                  "again with the same directories (" +
                  j.value("dirs", json::array()).dump() + ")");
    if (isFile(out + "/" + RunNames().manifest())) {
      // Merged and committed; the shards' files were being removed.
      RunLock lock(out, RunNames().lock());
      std::vector<std::pair<std::string, std::string>> rest;
      for (const json& f : j.value("shard_files", json::array()))
        if (f.is_array() && f.size() == 2 && f[0].is_string() && f[1].is_string())
          rest.emplace_back(f[0].get<std::string>(), f[1].get<std::string>());
      removeShardFiles(rest);
      fs::remove(journal_path, ec);
      if (log)
        std::fprintf(log, "handsynth: finished the merge into %s that was cut short\n",
                     out.c_str());
      return report;
    }
    resumed = true;
  }

  const std::vector<Shard> shards = findShards(dirs);
  if (shards.empty()) {
    // No shards: a whole run (e.g. a one-task array, --shard 0/1), or the merged run of an
    // earlier merge of these shards, is already what a merge makes.
    std::vector<std::string> places = dirs;
    if (std::find(given.begin(), given.end(), canonical(out)) == given.end() &&
        isFile(out + "/" + RunNames().record()))
      places.insert(places.begin(), out);
    for (const std::string& dir : places)
      for (const FoundRun& found : findRuns(dir)) {
        if (found.shard.sharded() || !found.record) continue;
        // Not while a run writes it (the note a killed run left in the lock goes as it is
        // released).
        std::optional<RunLock> lock;
        if (canonical(dir) == canonical(out)) lock.emplace(dir, found.names.lock());
        const RunFiles files = runFilesOf(found.record_text, found.names);
        const PriorRun state = inspectPriorRun(dir, found.names, files.lo);
        if (state.complete != files.hi - files.lo || !isFile(dir + "/" + found.names.dataset()))
          throw Error(dir + " holds one run, not shards, and it is incomplete: " +
                      std::to_string(state.complete) + " of " +
                      std::to_string(files.hi - files.lo) + " poses; rerun it with --resume");
        if (canonical(dir) != canonical(out))
          throw Error(dir + " holds one whole run, not shards: nothing to merge into " + out);
        if (log)
          std::fprintf(log, "handsynth: %s holds one whole run: nothing to merge\n", dir.c_str());
        report.poses = state.complete;
        return report;
      }
    std::string list;
    for (const std::string& d : dirs) list += (list.empty() ? "" : ", ") + d;
    throw Error(list + ": no shard run records (run-shard-*.json; made by generate --shard)");
  }
  const std::vector<const Shard*> order = checkOneRun(shards);
  makeDirectories(out);
  RunLock lock(out, RunNames().lock());
  if (!resumed &&
      (isFile(out + "/" + RunNames().manifest()) || isFile(out + "/" + RunNames().record())))
    throw Error(out + ": already holds a merged or single run (manifest.jsonl / run.json)");
  // No shard may still be running: their locks are held until the end.
  std::vector<std::unique_ptr<RunLock>> shard_locks;
  for (const Shard* s : order)
    shard_locks.push_back(std::make_unique<RunLock>(s->dir, s->found.names.lock()));
  // Temporaries of a merge that was killed: the merged files' (and the journal's) in `out`,
  // and the shards' own.
  {
    RunFiles merged = runFilesOf(order[0]->found.record_text, RunNames());
    merged.lo = order.front()->lo;
    merged.hi = order.back()->hi;
    merged.batch.push_back(kJournal);
    removeStaleTemporaries(out, merged);
    for (const Shard* s : order) removeStaleTemporaries(s->dir, s->files);
  }
  const MergePlan plan = checkShards(order, out, resumed);
  const std::vector<std::pair<std::string, std::string>> shard_files = shardFiles(order);
  if (!resumed) {
    json j;
    j["program"] = "handsynth merge";
    j["dirs"] = given;
    j["shard_files"] = json::array();
    for (const auto& [dir, rel] : shard_files) j["shard_files"].push_back({dir, rel});
    AtomicFile journal(journal_path, /*sync=*/true);
    journal.write(j.dump(1) + "\n");
    journal.commit();
  }

  report.shards = order.size();
  report.poses = plan.poses;
  std::vector<std::string> committed;
  try {
    moveListedFiles(plan, out, report.moved_files);
    writeMerged(plan, out, committed);
  } catch (const std::exception& e) {
    // Nothing changed: the merged files that were committed are removed, the moved files go
    // back to their shards, and the journal goes (a rerun starts afresh). If that fails too,
    // the journal stays and the same merge finishes the work.
    std::string note = "nothing changed: the shards are as they were";
    try {
      for (const std::string& path : committed) fs::remove(path, ec);
      moveListedFilesBack(plan, out);
      fs::remove(journal_path, ec);
    } catch (const std::exception& undo) {
      note = std::string("the moved files could not all go back (") + undo.what() +
             "); run the same merge again to finish it";
    }
    throw Error(std::string(e.what()) + " (merge stopped; " + note + ")");
  }
  shard_locks.clear();
  removeShardFiles(shard_files);
  fs::remove(journal_path, ec);
  if (log)
    std::fprintf(log, "handsynth: merged %zu shards, %zu poses, into %s (%zu files moved)\n",
                 report.shards, report.poses, out.c_str(), report.moved_files);
  return report;
}

bool printStatus(const std::vector<std::string>& dirs, std::FILE* out) {
  const std::vector<Shard> shards = findShards(dirs);
  if (shards.empty()) {
    // Whole runs: their progress.
    bool any = false, complete = true;
    for (const std::string& dir : dirs)
      for (const FoundRun& found : findRuns(dir)) {
        if (found.shard.sharded() || !found.record) continue;
        any = true;
        const RunFiles files = runFilesOf(found.record_text, found.names);
        const PriorRun state = inspectPriorRun(dir, found.names, files.lo);
        const size_t want = files.hi - files.lo;
        const bool done = state.complete == want && isFile(dir + "/" + found.names.dataset());
        complete &= done;
        std::fprintf(out, "run  %s  %zu of %zu poses  [%zu, %zu)%s%s\n", dir.c_str(),
                     state.complete, want, files.lo, files.hi,
                     done ? "  complete" : "  missing from pose ",
                     done ? "" : std::to_string(files.lo + state.complete).c_str());
      }
    if (!any) {
      std::string list;
      for (const std::string& d : dirs) list += (list.empty() ? "" : ", ") + d;
      throw Error(list + ": no run records (run.json or run-shard-*.json; made by generate)");
    }
    std::fprintf(out, "%s\n",
                 complete ? "complete: one whole run, nothing to merge"
                          : "incomplete: run the same command with --resume");
    return complete;
  }
  const size_t n = shards[0].found.shard.count;
  std::vector<const Shard*> by_index(n, nullptr);
  bool complete = true;
  for (const Shard& s : shards) {
    const size_t want = s.hi - s.lo;
    const bool done = s.state.complete == want && s.finished;
    complete &= done;
    std::fprintf(out, "shard %zu/%zu  %s  %zu of %zu poses  [%zu, %zu)%s%s\n", s.found.shard.index,
                 s.found.shard.count, s.dir.c_str(), s.state.complete, want, s.lo, s.hi,
                 done ? "  complete" : "  missing from pose ",
                 done ? "" : std::to_string(s.lo + s.state.complete).c_str());
    if (s.found.shard.index < n) by_index[s.found.shard.index] = &s;
  }
  for (size_t i = 0; i < n; ++i)
    if (!by_index[i]) {
      complete = false;
      std::fprintf(out, "shard %zu/%zu  not started (no record)\n", i, n);
    }
  std::fprintf(out, "%s\n",
               complete ? "all shards complete: run 'handsynth merge'"
                        : "incomplete: rerun the missing shards with --resume");
  return complete;
}

} // namespace hs
