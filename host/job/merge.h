// handsynth: the shards of a run made into the run. `generate --shard I/N` writes
// per-pose files under the names a single run uses, and its own manifest, run record, dataset
// record and batch arrays (names with "-shard-IIIII-of-NNNNN", host/job/run_dir.h).
// `handsynth merge` checks that the shards are one run, every one complete, none twice, and
// writes what the single run would have written, byte for byte: the manifest (the shards'
// records in order), the batched arrays (rows concatenated), the contact sheet, the run and
// dataset records (the sampler's totals summed); it moves shards' per-pose files from other
// directories into the output, then removes the shard files. `handsynth status` lists per
// shard how many poses are done and which are missing.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

namespace hs {

struct MergeReport {
  size_t shards = 0, poses = 0, moved_files = 0;
};

// Merges the shards found in `dirs` into out_dir (empty: dirs[0]). Throws hs::Error naming the
// shard, file or pose on a missing, duplicated, incomplete or inconsistent shard; nothing is
// removed then.
MergeReport runMerge(const std::vector<std::string>& dirs, const std::string& out_dir,
                     std::FILE* log);

// Per shard: done / expected poses, the first missing pose, whether its record says complete;
// and shards absent from every directory. Returns true when every shard is complete.
bool printStatus(const std::vector<std::string>& dirs, std::FILE* out);

} // namespace hs
