// handsynth: one run's claim on its output directory (issue 11): the names of its batch files
// (a shard's carry its suffix), the advisory lock held for the run, the run record that says
// which run the directory holds, and what an earlier run left there (its complete poses, for
// --resume; its files, for --overwrite; temporaries of a killed run, always cleaned).
#pragma once

#include "host/sinks/output_sink.h"

#include <cstddef>
#include <cstdint>
#include <string>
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
// Reads <dir>/<names.record()> and <dir>/<names.manifest()>; `first` is the index the run's
// first pose has. Throws hs::Error naming the file when it cannot be read.
PriorRun inspectPriorRun(const std::string& dir, const RunNames& names, size_t first);

// --overwrite: removes what an earlier run under these names wrote: the files its manifest
// lists, every per-pose file (name starting with its index) of poses [lo, hi) in the output
// folders, its batch arrays, manifest, record and run record. Other shards' files stay.
void removeRunOutputs(const std::string& dir, const RunNames& names, size_t lo, size_t hi);

// Temporaries (<file>.tmp.<pid>.<n>) of a killed run: those of poses [lo, hi) and of this run's
// batch files. Returns how many were removed.
size_t removeStaleTemporaries(const std::string& dir, const RunNames& names, size_t lo, size_t hi);

// The top-level keys whose values differ between two run records (JSON objects), as
// "key: old -> new" lines; empty when they are the same run.
std::string recordDifference(const std::string& old_record, const std::string& new_record);

// Before anything is written: every file the run will write directly under `dir` must not be
// a directory (or other non-file), and every folder it writes into must be a directory if it
// exists. Throws hs::Error naming the path.
void checkOutputPaths(const std::string& dir, const std::vector<std::string>& files,
                      const std::vector<std::string>& folders);

// FNV-1a 64 of a file's bytes, streamed (for the run record's input identity).
uint64_t fileFnv1a64(const std::string& path);

} // namespace hs
