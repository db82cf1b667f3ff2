// handsynth: one run's claim on its output directory: the names of its batch files
// (a shard's carry its suffix), the advisory lock held for the run, the run record that says
// which run the directory holds, and what an earlier run left there (its complete poses, for
// --resume; its files, for --overwrite; temporaries of a killed run, always cleaned).
#pragma once

#include "host/sinks/output_sink.h"

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

namespace hs {

// Which slice of the poses a run makes: shard `index` of `count` (count 1: the whole run).
struct ShardSpec {
  size_t index = 0, count = 1;
  bool sharded() const { return count > 1; }
  // Poses [first, first + n) split in `count` contiguous slices: this one's begin and end.
  size_t sliceBegin(size_t first, size_t n) const { return first + n * index / count; }
  size_t sliceEnd(size_t first, size_t n) const { return first + n * (index + 1) / count; }
};

// "I/N" (0 <= I < N <= 100000), or "slurm": I = SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN and
// N = SLURM_ARRAY_TASK_COUNT from the environment. Throws hs::Error naming the flag or
// variable.
ShardSpec parseShard(const std::string& text);

// The names of a run's files (RunNames, host/sinks/output_sink.h) for a shard.
RunNames runNames(const ShardSpec& shard);

// An advisory lock (flock) on <dir>/<name>, held until destruction. A second holder fails at
// once: hs::Error naming the lock file and the holder (pid, host, start time) it recorded.
class RunLock {
public:
  RunLock(const std::string& dir, const std::string& name);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;

private:
  int fd_ = -1;
};

// A run's files as its run record names them (the sinks' RunFileList, host/sinks/output_sink.h)
// and the poses they are for: what the run may have written into its directory, so what
// --overwrite removes and which temporaries are its own. Nothing else in the directory is.
struct RunFiles {
  RunNames names;                     // its manifest, records (and lock)
  std::vector<std::string> per_pose;  // patterns with "{pose}" for the pose's stem
  std::vector<std::string> batch;     // file names, its shard suffix applied
  std::vector<std::string> view_keys; // keys of a view's manifest record that name its files
  size_t lo = 0, hi = 0;              // its poses [lo, hi)
  // Whether `rel` (relative to the directory) is one of these files: its manifest or a record,
  // a batch file, or a per-pose pattern filled with the stem of a pose in [lo, hi).
  bool owns(const std::string& rel) const;
};

// The record's "files" object: the sinks' lists, batch names written with "{shard}" where the
// shard suffix goes (so the shards of one run have equal records but for their slice).
nlohmann::json runFilesJson(const RunFileList& list);
// The files a record names for a run under `names`; poses from its "slice". A record without
// "files" (or not a JSON object) names only the bookkeeping files.
RunFiles runFilesOf(const std::string& record_text, const RunNames& names);

// A run found in a directory by its bookkeeping names: run<suffix>.json and/or
// manifest<suffix>.jsonl, suffix "" or "-shard-IIIII-of-NNNNN".
struct FoundRun {
  ShardSpec shard;
  RunNames names;
  bool record = false, manifest = false;
  std::string record_text; // when record
};
// Every run record or manifest in `dir`, in name order.
std::vector<FoundRun> findRuns(const std::string& dir);

// The record without what differs between the shards of one run (shard, slice).
nlohmann::json runIdentity(nlohmann::json record);

// Calls fn(line) for each complete ('\n'-terminated) line of the file, in order, reading it
// in pieces (memory bounded by the longest line), until fn returns false. Returns the bytes of
// the lines fn accepted. Throws hs::Error naming the file when it cannot be read.
size_t forEachLine(const std::string& path, const std::function<bool(std::string_view)>& fn);

// What an earlier run left in the directory under these names.
struct PriorRun {
  bool record = false;   // its run record exists
  bool manifest = false; // its manifest exists
  std::string record_text;
  // The manifest's complete records: whole lines that parse, with indices first, first+1, ...
  // (a torn or bad tail is not counted), their bytes, and the sampler's totals over them.
  size_t complete = 0, complete_bytes = 0;
  size_t rejected_draws = 0, unresolved = 0;
  bool any() const { return record || manifest; }
};
// Reads <dir>/<names.record()> and streams <dir>/<names.manifest()>; `first` is the index the
// run's first pose has. Throws hs::Error naming the file when it cannot be read.
PriorRun inspectPriorRun(const std::string& dir, const RunNames& names, size_t first);

// The per-pose files a manifest record lists (every path in its "files", and in each view's
// record the values of `view_keys`), relative to the output directory; never a path leaving
// it.
std::vector<std::string> listedFiles(const nlohmann::json& record,
                                     const std::vector<std::string>& view_keys);

// --overwrite: removes what an earlier run wrote: the files its manifest lists, the files its
// record names (RunFiles::owns: per-pose files of its poses, batch files), its manifest and
// records, and its temporaries. Nothing else: another shard's files and a user's files stay.
void removeRunOutputs(const std::string& dir, const RunFiles& run);

// Temporaries (<file>.tmp.<pid>.<n>) of a killed run: those of files the run owns. Returns how
// many were removed.
size_t removeStaleTemporaries(const std::string& dir, const RunFiles& run);

// The values that differ between two run records (JSON objects), as "key: old -> new" lines,
// nested keys named by their path ("sampler.seed: 1 -> 2"); empty when they are the same run.
std::string recordDifference(const std::string& old_record, const std::string& new_record);

// A run's claim on its output directory, held for the run's whole length. The constructor
// refuses (hs::Error, nothing written) a directory holding any other run (another shard layout,
// another run's shards, a whole run beside shards, or these names with another record) unless
// `overwrite`, which removes that run first; shards of the same run share the directory. It
// then holds the lock, checks the paths the run writes, removes temporaries of a killed run,
// and writes the run record, or with `resume` and the same record continues after the poses
// the earlier run completed.
class RunDirectory {
public:
  enum class Claim { kFresh, kResume, kOverwrite };
  RunDirectory(const std::string& dir, const ShardSpec& shard, const std::string& record,
               Claim claim, std::FILE* notes);
  RunDirectory(const RunDirectory&) = delete;
  RunDirectory& operator=(const RunDirectory&) = delete;

  const std::string& dir() const { return dir_; }
  const RunNames& names() const { return own_.names; }
  // Poses of this run's slice that an earlier run completed and listed (resume: continue after
  // them), and that run's manifest state.
  size_t resumed() const { return resumed_; }
  const PriorRun& prior() const { return prior_; }

private:
  std::vector<FoundRun> otherRuns(const std::string& record, bool sharded, size_t count,
                                  bool overwrite) const;

  std::string dir_;
  RunFiles own_;
  PriorRun prior_;
  size_t resumed_ = 0;
  std::unique_ptr<RunLock> lock_;
};

// Before anything is written: every file the run will write directly under `dir` must not be
// a directory (or other non-file), and every folder it writes into must be a directory if it
// exists. Throws hs::Error naming the path.
void checkOutputPaths(const std::string& dir, const std::vector<std::string>& files,
                      const std::vector<std::string>& folders);

// FNV-1a 64 of a file's bytes, streamed (for the run record's input identity).
uint64_t fileFnv1a64(const std::string& path);

} // namespace hs
