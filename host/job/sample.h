// handsynth: the `sample` job: draws poses with hs::PoseSampler and writes them as a
// pose file (.csv or .npy) with a run record beside it, and the plausibility test the sampler
// is given (the interpenetration measure on the posed mesh).
#pragma once

#include "host/model/profile.h"
#include "host/poses/sampler.h"

#include <cstdio>
#include <string>

namespace hs {

// Penetration (mm, hs::measurePenetration) of a pose's mesh at kPenetrationTess
// (host/job/pipeline.h), the runs' measure; safe to call from several threads.
PenetrationCheck makePenetrationCheck(const HandProfile& profile);

// The fields every run record starts with (no braces): program, version, the profile's name and
// the FNV-1a 64 hash of its file's bytes (no paths: a record is the same on any machine).
std::string recordHeaderFields(const HandProfile& profile);

// The run record of a sampler: recordHeaderFields, the sampler's settings, and the totals so
// far. One JSON object.
// A sampler's dataset record (samplerRecordJson's text, read from `path`) with its totals
// replaced: the record of shards merged into one run. Throws hs::Error naming `path` when a
// total is not in it.
std::string withSamplerTotals(const std::string& record, const std::string& path, size_t samples,
                              size_t rejected_draws, size_t unresolved);

std::string samplerRecordJson(const PoseSampler& sampler, const SamplerTotals& totals,
                              const std::string& extra_fields = "");

struct SampleJobOptions {
  SamplerOptions sampler;
  std::string profile = "default";
  std::string out; // .csv or .npy
  bool quiet = false;
  // 2: every sample gets a second hand (host/job/two_hands.h, seeded by the sampler's seed, as
  // `generate --sample ... --hands 2` draws it), written as left_* columns (.csv only).
  int hands = 1;
};

struct SampleReport {
  size_t samples = 0, rejected_draws = 0, unresolved = 0;
  double seconds = 0;
  std::string record; // path of the run record (<out>.json)
};

// Writes `out` (CSV: id, time_s for sequences, the 26 DOFs, the 12 shape factors when
// sampled; NPY: float32 (count, 26), or (count, 38) with shapes; ids and times in the record)
// and `<out>.json`, both or neither, under their final names only when complete (a name taken by
// a non-file is refused before any draw). Throws hs::Error naming the option or file, and
// hs::Interrupted when a signal (host/job/interrupt.h) stopped it: nothing written then, no
// temporary left.
SampleReport runSample(const SampleJobOptions& options, std::FILE* log);

} // namespace hs
