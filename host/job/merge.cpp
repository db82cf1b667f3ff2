#include "host/job/merge.h"

#include "host/io/png.h"
#include "host/job/run_dir.h"
#include "host/render/preview.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/npy.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <memory>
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
  RunFiles files; // what its record names (batch files with its suffix)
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
        throw Error(dir + "/" + found.names.manifest() + ": a shard's manifest without its run record (" +
                    found.names.record() + ")");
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
          !s.record["outputs"].is_object() ||
          !s.record["outputs"].value("contact_sheet_poses", json()).is_number_unsigned() ||
          !s.record["outputs"].value("preview", json()).is_boolean())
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
         std::to_string(s.found.shard.count) + " in " + s.dir + " is incomplete: " +
         std::to_string(s.state.complete) + " of " + std::to_string(s.hi - s.lo) +
         " poses (first missing: pose " + std::to_string(s.lo + s.state.complete) +
         "); rerun it with --resume";
}

// Calls fn(rel) for every per-pose file the shard's complete manifest records list.
void forEachListedFile(const Shard& s, const std::function<void(const std::string&)>& fn) {
  size_t records = 0;
  forEachLine(s.path(s.found.names.manifest()), [&](std::string_view line) {
    if (records++ == s.state.complete) return false;
    for (const std::string& rel : listedFiles(json::parse(line, nullptr, false))) fn(rel);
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
    for (size_t n; (n = std::fread(buf.data(), 1, buf.size(), in.get())) > 0;) copy.write(buf.data(), n);
    if (std::ferror(in.get())) throw Error(from.string() + ": cannot read: " + std::strerror(errno));
    copy.commit();
  }
  fs::remove(from, ec);
  if (ec) throw Error(from.string() + ": cannot remove after copying: " + ec.message());
}

// A batch array of a shard: its header, checked to hold `rows` rows of `row_floats` floats.
NpyHeader checkedArray(const std::string& path, size_t rows, size_t row_floats) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw Error(path + ": cannot read: " + std::strerror(errno));
  std::vector<char> head(128);
  if (std::fread(head.data(), 1, head.size(), f.get()) != head.size())
    throw Error(path + ": truncated header");
  const NpyHeader h = parseNpyHeader(path, head.data(), head.size(), false);
  if (h.shape.size() != 3 || h.shape[0] < rows || h.shape[2] != 3 ||
      (row_floats && h.shape[1] * 3 != row_floats))
    throw Error(path + ": shape " + npyShapeText(h.shape) + ", expected at least " +
                std::to_string(rows) + " rows of the run's vertices");
  const unsigned long long need = h.data_offset + rows * h.shape[1] * 3 * sizeof(float);
  if (fileSizeOrZero(path) < need)
    throw Error(path + ": truncated: " + std::to_string(fileSizeOrZero(path)) + " bytes, " +
                std::to_string(need) + " needed for its " + std::to_string(rows) + " poses");
  return h;
}

// A number field of the dataset record, replaced (the record is written by one function,
// host/job/sample.cpp samplerRecordJson, so the text is regular).
std::string replaceCount(const std::string& path, const std::string& text, const std::string& key,
                         size_t value) {
  const std::string field = "\"" + key + "\":";
  const size_t at = text.find(field);
  if (at == std::string::npos) throw Error(path + ": no field " + field);
  size_t end = at + field.size();
  while (end < text.size() && text[end] >= '0' && text[end] <= '9') ++end;
  return text.substr(0, at) + field + std::to_string(value) + text.substr(end);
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
  bool arrays = false;      // batched vertices/normals to join
  size_t vertex_floats = 0; // per row
  std::string dataset;      // the merged dataset record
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
    names.insert(names.end(), {"manifest.jsonl", "run.json", "dataset.json"});
    for (const std::string& name : names)
      if (fs::exists(fs::path(out) / name))
        throw Error(out + "/" + name + ": exists already; the merge writes it (remove it, or "
                                       "merge into another directory)");
  }
  plan.arrays = std::find(first.files.batch.begin(), first.files.batch.end(),
                          first.found.names.batch("vertices")) != first.files.batch.end();
  if (plan.arrays) {
    for (const Shard* s : order)
      for (const char* stem : {"vertices", "normals"}) {
        const NpyHeader h =
            checkedArray(s->path(s->found.names.batch(stem)), s->state.complete, plan.vertex_floats);
        plan.vertex_floats = h.shape[1] * 3;
        need += s->state.complete * plan.vertex_floats * sizeof(float) + 128;
      }
    for (const char* stem : {"faces", "part_ids"})
      if (!isFile(first.path(first.found.names.batch(stem))))
        throw Error(first.path(first.found.names.batch(stem)) + ": missing");
  }
  const std::string dataset_path = first.path(first.found.names.dataset());
  plan.dataset = readFile(dataset_path);
  if (first.record.contains("sampler")) {
    size_t rejected = 0, unresolved = 0;
    for (const Shard* s : order)
      rejected += s->state.rejected_draws, unresolved += s->state.unresolved;
    plan.dataset = replaceCount(dataset_path, plan.dataset, "samples", plan.poses);
    plan.dataset = replaceCount(dataset_path, plan.dataset, "rejected_draws", rejected);
    plan.dataset = replaceCount(dataset_path, plan.dataset, "unresolved", unresolved);
  }
  struct statvfs fsinfo;
  if (::statvfs(out.c_str(), &fsinfo) == 0) {
    const unsigned long long free_bytes =
        (unsigned long long)fsinfo.f_bavail * (unsigned long long)fsinfo.f_frsize;
    need += 1 << 20; // the records and the contact sheet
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

// The merged files (manifest, arrays, contact sheet, records), committed with the manifest
// last: a merged manifest means the rest is in place.
void writeMerged(const MergePlan& plan, const std::string& out, std::vector<std::string>& committed) {
  const Shard& first = *plan.order[0];
  const json& rec0 = first.record;
  AtomicFile manifest(out + "/manifest.jsonl", /*sync=*/true);
  std::vector<char> buf(size_t(1) << 20);
  auto copyBytes = [&](const std::string& path, size_t offset, size_t bytes, AtomicFile& to) {
    FilePtr f(std::fopen(path.c_str(), "rb"));
    if (!f) throw Error(path + ": cannot read: " + std::strerror(errno));
    if (std::fseek(f.get(), long(offset), SEEK_SET) != 0)
      throw Error(path + ": cannot seek: " + std::strerror(errno));
    while (bytes > 0) {
      const size_t want = std::min(bytes, buf.size());
      if (std::fread(buf.data(), 1, want, f.get()) != want) throw Error(path + ": truncated");
      to.write(buf.data(), want);
      bytes -= want;
    }
  };
  for (const Shard* s : plan.order)
    copyBytes(s->path(s->found.names.manifest()), 0, s->state.complete_bytes, manifest);
  // The batched arrays: the rows of every shard under one header; faces and parts as shard 0's.
  std::vector<std::unique_ptr<AtomicFile>> files;
  if (plan.arrays) {
    for (const char* stem : {"vertices", "normals"}) {
      auto file = std::make_unique<AtomicFile>(out + "/" + stem + ".npy", /*sync=*/true);
      file->write(npyHeader(NpyType::kFloat32, {plan.poses, plan.vertex_floats / 3, 3}, 128));
      for (const Shard* s : plan.order) {
        const std::string path = s->path(s->found.names.batch(stem));
        copyBytes(path, checkedArray(path, s->state.complete, plan.vertex_floats).data_offset,
                  s->state.complete * plan.vertex_floats * sizeof(float), *file);
      }
      files.push_back(std::move(file));
    }
    for (const char* stem : {"faces", "faces_left", "part_ids"}) {
      const std::string path = first.path(first.found.names.batch(stem));
      if (!isFile(path)) continue;
      files.push_back(std::make_unique<AtomicFile>(out + "/" + stem + ".npy", /*sync=*/true));
      files.back()->write(readFile(path));
    }
  }
  // The contact sheet of the run's first poses, from their previews.
  const size_t sheet_poses = rec0["outputs"]["contact_sheet_poses"].get<size_t>();
  if (rec0["outputs"]["preview"].get<bool>() && plan.poses > 0) {
    std::vector<Rgb8Image> images;
    for (size_t i = 0; i < std::min(sheet_poses, plan.poses); ++i) {
      const std::string path = out + "/previews/" + poseStem(first.lo + i) + ".png";
      if (!isFile(path)) break; // a pose without a view has no preview
      images.push_back(readPng(path));
    }
    if (!images.empty()) {
      const std::string path = out + "/previews/contact_sheet.png";
      writePng(path, contactSheet(images, 4));
      committed.push_back(path);
    }
  }
  // The records: the run's (one shard of one), and the dataset's with the totals summed.
  json run = rec0;
  run["shard"] = {0, 1};
  run["slice"] = {rec0["poses_in_run"][0],
                  rec0["poses_in_run"][0].get<size_t>() + rec0["poses_in_run"][1].get<size_t>()};
  files.push_back(std::make_unique<AtomicFile>(out + "/run.json", /*sync=*/true));
  files.back()->write(run.dump(1) + "\n");
  files.push_back(std::make_unique<AtomicFile>(out + "/dataset.json", /*sync=*/true));
  files.back()->write(plan.dataset);
  for (auto& f : files) {
    f->commit();
    committed.push_back(f->path());
  }
  manifest.commit();
}

// The shards' own files (manifest, records, batch arrays, lock), once the merge is in place.
void removeShardFiles(const std::vector<std::pair<std::string, std::string>>& shard_files) {
  std::error_code ec;
  for (const auto& [dir, rel] : shard_files) fs::remove(fs::path(dir) / rel, ec);
}

std::vector<std::pair<std::string, std::string>> shardFiles(const std::vector<const Shard*>& order) {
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
      throw Error(journal_path + ": a merge of other directories was cut short here; run it "
                                 "again with the same directories (" +
                  j.value("dirs", json::array()).dump() + ")");
    if (isFile(out + "/manifest.jsonl")) {
      // Merged and committed; the shards' files were being removed.
      RunLock lock(out, RunNames().lock());
      std::vector<std::pair<std::string, std::string>> rest;
      for (const json& f : j.value("shard_files", json::array()))
        if (f.is_array() && f.size() == 2 && f[0].is_string() && f[1].is_string())
          rest.emplace_back(f[0].get<std::string>(), f[1].get<std::string>());
      removeShardFiles(rest);
      fs::remove(journal_path, ec);
      if (log) std::fprintf(log, "handsynth: finished the merge into %s that was cut short\n", out.c_str());
      return report;
    }
    resumed = true;
  }

  const std::vector<Shard> shards = findShards(dirs);
  if (shards.empty()) {
    // No shards: a whole run (e.g. a one-task array, --shard 0/1) is already what a merge
    // makes.
    for (const std::string& dir : dirs)
      for (const FoundRun& found : findRuns(dir)) {
        if (found.shard.sharded() || !found.record) continue;
        const RunFiles files = runFilesOf(found.record_text, found.names);
        const PriorRun state = inspectPriorRun(dir, found.names, files.lo);
        if (state.complete != files.hi - files.lo || !isFile(dir + "/" + found.names.dataset()))
          throw Error(dir + " holds one run, not shards, and it is incomplete: " +
                      std::to_string(state.complete) + " of " + std::to_string(files.hi - files.lo) +
                      " poses; rerun it with --resume");
        if (canonical(dir) != canonical(out))
          throw Error(dir + " holds one whole run, not shards: nothing to merge into " + out);
        if (log) std::fprintf(log, "handsynth: %s holds one whole run: nothing to merge\n", dir.c_str());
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
  if (!resumed && (isFile(out + "/manifest.jsonl") || isFile(out + "/run.json")))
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
        const bool done =
            state.complete == want && isFile(dir + "/" + found.names.dataset());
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
    std::fprintf(out, "%s\n", complete ? "complete: one whole run, nothing to merge"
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
    std::fprintf(out, "shard %zu/%zu  %s  %zu of %zu poses  [%zu, %zu)%s%s\n",
                 s.found.shard.index, s.found.shard.count, s.dir.c_str(), s.state.complete, want,
                 s.lo, s.hi, done ? "  complete" : "  missing from pose ",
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
