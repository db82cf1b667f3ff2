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
#include <map>
#include <memory>
#include <system_error>

namespace hs {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

struct Shard {
  std::string dir;
  ShardSpec spec;
  RunNames names;
  json record;
  std::string record_path;
  size_t lo = 0, hi = 0; // its slice
  PriorRun state;        // its manifest's complete records
  bool finished = false; // its dataset record exists (written when the shard completed)
};

// "run-shard-IIIII-of-NNNNN.json" (five digits each) -> I, N.
bool shardRecordName(const std::string& name, size_t& index, size_t& count) {
  const std::string head = "run-shard-", mid = "-of-", tail = ".json";
  if (name.size() != head.size() + 5 + mid.size() + 5 + tail.size()) return false;
  if (name.compare(0, head.size(), head) != 0 ||
      name.compare(head.size() + 5, mid.size(), mid) != 0 ||
      name.compare(name.size() - tail.size(), tail.size(), tail) != 0)
    return false;
  const std::string a = name.substr(head.size(), 5),
                    b = name.substr(head.size() + 5 + mid.size(), 5);
  for (char c : a + b)
    if (c < '0' || c > '9') return false;
  index = std::stoul(a);
  count = std::stoul(b);
  return true;
}

// Every shard run record in the directories (run-shard-IIIII-of-NNNNN.json).
std::vector<Shard> findShards(const std::vector<std::string>& dirs) {
  std::vector<Shard> shards;
  for (const std::string& dir : dirs) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw Error(dir + ": not a directory");
    std::vector<std::string> files;
    for (const auto& e : fs::directory_iterator(dir, ec)) files.push_back(e.path().filename());
    std::sort(files.begin(), files.end());
    for (const std::string& f : files) {
      size_t index = 0, count = 0;
      if (!shardRecordName(f, index, count)) continue;
      Shard s;
      s.dir = dir;
      s.spec.index = index;
      s.spec.count = count;
      s.names = runNames(s.spec);
      s.record_path = dir + "/" + f;
      s.record = json::parse(readFile(s.record_path), nullptr, false);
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
        throw Error(s.record_path + ": not a handsynth shard run record");
      s.lo = s.record["slice"][0].get<size_t>();
      s.hi = s.record["slice"][1].get<size_t>();
      s.state = inspectPriorRun(dir, s.names, s.lo);
      s.finished = fs::exists(dir + "/" + s.names.dataset(), ec);
      shards.push_back(std::move(s));
    }
  }
  if (shards.empty()) {
    std::string list;
    for (const std::string& d : dirs) list += (list.empty() ? "" : ", ") + d;
    throw Error(list + ": no shard run records (run-shard-*.json; made by generate --shard)");
  }
  return shards;
}

// The record without what differs between shards of one run.
json identity(json record) {
  record.erase("shard");
  record.erase("slice");
  return record;
}

// Shards by index; throws naming a duplicated or missing shard or a record of another run.
std::vector<const Shard*> checkOneRun(const std::vector<Shard>& shards) {
  const Shard& first = shards[0];
  const size_t n = first.spec.count;
  std::vector<const Shard*> by_index(n, nullptr);
  const json id = identity(first.record);
  for (const Shard& s : shards) {
    if (s.spec.count != n)
      throw Error(s.record_path + ": shard of " + std::to_string(s.spec.count) + ", but " +
                  first.record_path + " is a shard of " + std::to_string(n));
    if (identity(s.record) != id)
      throw Error(s.record_path + ": not the same run as " + first.record_path + ":\n" +
                  recordDifference(identity(first.record).dump(), identity(s.record).dump()));
    if (by_index[s.spec.index])
      throw Error("shard " + std::to_string(s.spec.index) + " of " + std::to_string(n) +
                  " found twice: " + by_index[s.spec.index]->record_path + " and " + s.record_path);
    by_index[s.spec.index] = &s;
  }
  for (size_t i = 0; i < n; ++i)
    if (!by_index[i])
      throw Error("shard " + std::to_string(i) + " of " + std::to_string(n) +
                  " is missing (no run-shard-" + runNames({i, n}).suffix.substr(7) +
                  ".json in the directories given)");
  return by_index;
}

// Moves `rel` from one output directory to another (a copy when they are on different file
// systems).
void moveFile(const std::string& from_dir, const std::string& to_dir, const std::string& rel) {
  const fs::path from = fs::path(from_dir) / rel, to = fs::path(to_dir) / rel;
  std::error_code ec;
  fs::create_directories(to.parent_path(), ec);
  fs::rename(from, to, ec);
  if (!ec) return;
  if (ec != std::errc::cross_device_link)
    throw Error(from.string() + ": cannot move to " + to.string() + ": " + ec.message());
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, ec);
  if (ec) throw Error(from.string() + ": cannot copy to " + to.string() + ": " + ec.message());
  fs::remove(from, ec);
}

// The per-pose files a manifest's complete part lists.
std::vector<std::string> listedFiles(const std::string& manifest_text) {
  std::vector<std::string> out;
  size_t pos = 0;
  while (pos < manifest_text.size()) {
    const size_t nl = manifest_text.find('\n', pos);
    if (nl == std::string::npos) break;
    const json rec = json::parse(manifest_text.substr(pos, nl - pos));
    pos = nl + 1;
    if (rec.contains("files"))
      for (const auto& [key, value] : rec["files"].items())
        if (value.is_string() && value.get<std::string>().find('/') != std::string::npos)
          out.push_back(value.get<std::string>());
    if (rec.contains("views"))
      for (const json& v : rec["views"])
        for (const char* key : {"file", "depth_png16"})
          if (v.contains(key) && v[key].is_string()) out.push_back(v[key].get<std::string>());
  }
  return out;
}

// A number field of the dataset record, replaced (the record is written by one function,
// host/job/sample.cpp samplerRecordJson, so the text is regular).
std::string replaceCount(const std::string& text, const std::string& key, size_t value) {
  const std::string field = "\"" + key + "\":";
  const size_t at = text.find(field);
  if (at == std::string::npos) throw Error("dataset record: no field " + field);
  size_t end = at + field.size();
  while (end < text.size() && text[end] >= '0' && text[end] <= '9') ++end;
  return text.substr(0, at) + field + std::to_string(value) + text.substr(end);
}

} // namespace

MergeReport runMerge(const std::vector<std::string>& dirs, const std::string& out_arg,
                     std::FILE* log) {
  if (dirs.empty()) throw Error("merge: give the shards' output directories");
  const std::string out = out_arg.empty() ? dirs[0] : out_arg;
  const std::vector<Shard> shards = findShards(dirs);
  const std::vector<const Shard*> order = checkOneRun(shards);
  makeDirectories(out);
  RunLock lock(out, RunNames().lock());
  // No shard may still be running, and every one must be complete.
  for (const Shard* s : order) {
    RunLock shard_lock(s->dir, s->names.lock());
    const size_t want = s->hi - s->lo;
    if (s->state.complete != want || !s->finished)
      throw Error("shard " + std::to_string(s->spec.index) + " of " +
                  std::to_string(s->spec.count) + " in " + s->dir +
                  " is incomplete: " + std::to_string(s->state.complete) + " of " +
                  std::to_string(want) + " poses (first missing: pose " +
                  std::to_string(s->lo + s->state.complete) + "); rerun it with --resume");
  }
  const json& rec0 = order[0]->record;
  const std::string out_manifest = out + "/manifest.jsonl";
  std::error_code ec;
  if (fs::exists(out_manifest, ec) || fs::exists(out + "/run.json", ec))
    throw Error(out + ": already holds a merged or single run (manifest.jsonl / run.json)");

  MergeReport report;
  report.shards = order.size();
  // The manifest: the shards' records in order; their files moved into `out`.
  AtomicFile manifest(out_manifest, /*sync=*/true);
  for (const Shard* s : order) {
    const std::string text = readFile(s->dir + "/" + s->names.manifest());
    const std::string listed = text.substr(0, s->state.complete_bytes);
    if (!fs::equivalent(s->dir, out, ec))
      for (const std::string& rel : listedFiles(listed)) {
        moveFile(s->dir, out, rel);
        ++report.moved_files;
      }
    manifest.write(listed);
    report.poses += s->state.complete;
  }
  // The batched arrays: the rows of every shard under one header; faces and parts as shard 0's.
  std::vector<std::unique_ptr<AtomicFile>> arrays;
  const std::string vertices0 = order[0]->dir + "/" + order[0]->names.batch("vertices");
  if (fs::exists(vertices0, ec)) {
    for (const char* stem : {"vertices", "normals"}) {
      auto file = std::make_unique<AtomicFile>(out + "/" + stem + ".npy");
      size_t vertex_count = 0;
      for (const Shard* s : order) {
        const std::string path = s->dir + "/" + s->names.batch(stem);
        FilePtr f(std::fopen(path.c_str(), "rb"));
        if (!f) throw Error(path + ": cannot read: " + std::strerror(errno));
        std::vector<char> head(128);
        if (std::fread(head.data(), 1, head.size(), f.get()) != head.size())
          throw Error(path + ": truncated header");
        const NpyHeader h = parseNpyHeader(path, head.data(), head.size(), false);
        if (h.shape.size() != 3 || h.shape[0] < s->state.complete)
          throw Error(path + ": shape " + npyShapeText(h.shape) + ", expected at least " +
                      std::to_string(s->state.complete) + " rows");
        if (s == order[0]) {
          vertex_count = h.shape[1];
          file->write(npyHeader(NpyType::kFloat32, {report.poses, vertex_count, 3}, 128));
        }
        std::fseek(f.get(), long(h.data_offset), SEEK_SET);
        size_t left = s->state.complete * vertex_count * 3 * sizeof(float);
        std::vector<char> buf(size_t(1) << 20);
        while (left > 0) {
          const size_t want = std::min(left, buf.size());
          if (std::fread(buf.data(), 1, want, f.get()) != want) throw Error(path + ": truncated");
          file->write(buf.data(), want);
          left -= want;
        }
      }
      arrays.push_back(std::move(file));
    }
    for (const char* stem : {"faces", "faces_left", "part_ids"}) {
      const std::string path = order[0]->dir + "/" + order[0]->names.batch(stem);
      if (!fs::exists(path, ec)) continue;
      arrays.push_back(std::make_unique<AtomicFile>(out + "/" + stem + ".npy"));
      arrays.back()->write(readFile(path));
    }
  }
  // The contact sheet of the run's first poses, from their previews.
  std::unique_ptr<AtomicFile> sheet_file;
  const size_t sheet_poses = rec0["outputs"]["contact_sheet_poses"].get<size_t>();
  if (rec0["outputs"]["preview"].get<bool>() && report.poses > 0) {
    std::vector<Rgb8Image> images;
    const size_t first = order[0]->lo;
    for (size_t i = 0; i < std::min(sheet_poses, report.poses); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "%06zu", first + i);
      const std::string path = out + "/previews/" + name + ".png";
      if (!fs::exists(path, ec)) break; // a pose without a view has no preview
      images.push_back(readPng(path));
    }
    if (!images.empty()) writePng(out + "/previews/contact_sheet.png", contactSheet(images, 4));
  }
  // The records: the run's (one shard of one), and the dataset's with the totals summed.
  json run = rec0;
  run["shard"] = {0, 1};
  run["slice"] = {rec0["poses_in_run"][0],
                  rec0["poses_in_run"][0].get<size_t>() + rec0["poses_in_run"][1].get<size_t>()};
  AtomicFile run_file(out + "/run.json", /*sync=*/true);
  run_file.write(run.dump(1) + "\n");
  std::string dataset = readFile(order[0]->dir + "/" + order[0]->names.dataset());
  if (rec0.contains("sampler")) {
    size_t rejected = 0, unresolved = 0;
    for (const Shard* s : order)
      rejected += s->state.rejected_draws, unresolved += s->state.unresolved;
    dataset = replaceCount(dataset, "samples", report.poses);
    dataset = replaceCount(dataset, "rejected_draws", rejected);
    dataset = replaceCount(dataset, "unresolved", unresolved);
  }
  AtomicFile dataset_file(out + "/dataset.json", /*sync=*/true);
  dataset_file.write(dataset);

  for (auto& a : arrays) a->commit();
  run_file.commit();
  dataset_file.commit();
  manifest.commit(); // last: a merged manifest means the rest is in place
  // The shards' own files, now merged.
  for (const Shard* s : order)
    for (const std::string& f :
         {s->names.manifest(), s->names.record(), s->names.dataset(), s->names.lock(),
          s->names.batch("vertices"), s->names.batch("normals"), s->names.batch("faces"),
          s->names.batch("faces_left"), s->names.batch("part_ids"), s->names.contactSheet()})
      fs::remove(fs::path(s->dir) / f, ec);
  if (log)
    std::fprintf(log, "handsynth: merged %zu shards, %zu poses, into %s (%zu files moved)\n",
                 report.shards, report.poses, out.c_str(), report.moved_files);
  return report;
}

bool printStatus(const std::vector<std::string>& dirs, std::FILE* out) {
  const std::vector<Shard> shards = findShards(dirs);
  const size_t n = shards[0].spec.count;
  std::vector<const Shard*> by_index(n, nullptr);
  bool complete = true;
  for (const Shard& s : shards) {
    const size_t want = s.hi - s.lo;
    const bool done = s.state.complete == want && s.finished;
    complete &= done;
    std::fprintf(out, "shard %zu/%zu  %s  %zu of %zu poses  [%zu, %zu)%s%s\n", s.spec.index,
                 s.spec.count, s.dir.c_str(), s.state.complete, want, s.lo, s.hi,
                 done ? "  complete" : "  missing from pose ",
                 done ? "" : std::to_string(s.lo + s.state.complete).c_str());
    if (s.spec.index < n) by_index[s.spec.index] = &s;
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
