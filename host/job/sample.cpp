#include "host/job/sample.h"

#include "host/eval/posed_mesh.h"
#include "host/job/interrupt.h"
#include "host/job/pipeline.h"
#include "host/job/two_hands.h"
#include "host/model/dofs.h"
#include "host/model/shape.h"
#include "host/model/topology.h"
#include "host/render/penetration.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/hash.h"
#include "host/util/json_text.h"
#include "host/util/npy.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <chrono>
#include <cinttypes>
#include <cstring>
#include <memory>
#include <sys/stat.h>
#include <vector>

#ifndef HANDSYNTH_VERSION
#define HANDSYNTH_VERSION "unknown"
#endif

namespace hs {

namespace {

bool endsWith(const std::string& s, const char* suffix) {
  const size_t n = std::strlen(suffix);
  return s.size() >= n && s.compare(s.size() - n, n, suffix) == 0;
}

constexpr size_t kChunk = 4096;

// An output name taken by something that is not a file (a directory, say) is refused before
// any sample is drawn, naming it.
void checkWritable(const std::string& path) {
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode))
    throw Error(path + ": exists and is not a regular file (sample writes it)");
}

} // namespace

PenetrationCheck makePenetrationCheck(const HandProfile& profile) {
  struct Shared {
    HandProfile prof;
    std::shared_ptr<const HandPenetrationModel> model;
  };
  auto shared = std::make_shared<Shared>();
  shared->prof = profile;
  shared->model = handPenetrationModel(profile);
  return [shared](const float* pose, const float* shape) {
    const Topology& topo = *shared->model->topo;
    const PosedBatch hand = shape ? posedMesh(shapedRig(shared->prof, shape), topo, pose)
                                  : posedMesh(shared->prof, topo, pose);
    return measurePenetration(shared->model->model, hand.positions.data()).depth_mm;
  };
}

std::string recordHeaderFields(const HandProfile& prof) {
  char hash[32];
  std::snprintf(hash, sizeof hash, "%016" PRIx64, fnv1a64(readFile(prof.origin)));
  std::string s;
  appendKey(s, "program");
  appendJsonString(s, "handsynth");
  s += ',';
  appendKey(s, "version");
  appendJsonString(s, HANDSYNTH_VERSION);
  s += ',';
  appendKey(s, "profile");
  appendJsonString(s, prof.name);
  s += ',';
  appendKey(s, "profile_fnv1a64");
  appendJsonString(s, hash);
  return s;
}

std::string samplerRecordJson(const PoseSampler& sampler, const SamplerTotals& totals,
                              const std::string& extra_fields) {
  std::string s = "{" + recordHeaderFields(sampler.profile());
  s += ',';
  appendKey(s, "sampler");
  s += sampler.settingsJson();
  s += ',';
  appendKey(s, "samples");
  s += std::to_string(totals.samples.load());
  s += ',';
  appendKey(s, "rejected_draws");
  s += std::to_string(totals.rejected_draws.load());
  s += ',';
  appendKey(s, "unresolved");
  s += std::to_string(totals.unresolved.load());
  s += extra_fields;
  s += "}\n";
  return s;
}

std::string withSamplerTotals(const std::string& record, const std::string& path, size_t samples,
                              size_t rejected_draws, size_t unresolved) {
  // The record is written by samplerRecordJson alone, so each total is one "key":digits.
  auto replace = [&](const std::string& text, const std::string& key, size_t value) {
    const std::string field = "\"" + key + "\":";
    const size_t at = text.find(field);
    if (at == std::string::npos) throw Error(path + ": no field " + field);
    size_t end = at + field.size();
    while (end < text.size() && text[end] >= '0' && text[end] <= '9') ++end;
    return text.substr(0, at) + field + std::to_string(value) + text.substr(end);
  };
  return replace(replace(replace(record, "samples", samples), "rejected_draws", rejected_draws),
                 "unresolved", unresolved);
}

SampleReport runSample(const SampleJobOptions& opt, std::FILE* log) {
  const auto t0 = std::chrono::steady_clock::now();
  const bool csv = endsWith(opt.out, ".csv"), npy = endsWith(opt.out, ".npy");
  if (!csv && !npy) throw Error("--out: '" + opt.out + "': expected a .csv or .npy file name");
  const HandProfile profile = loadProfile(opt.profile);
  const PoseSampler sampler(profile, opt.sampler,
                            opt.sampler.max_penetration_mm > 0 ? makePenetrationCheck(profile)
                                                               : PenetrationCheck());
  const size_t count = opt.sampler.count;
  const bool sequence = opt.sampler.mode == SampleMode::kSequence;
  const bool named = opt.sampler.mode == SampleMode::kGestures || sequence;
  const bool shaped = opt.sampler.shapes == ShapeMode::kSample;
  const size_t row_floats = size_t(kNumDofs) + (shaped ? size_t(kShapeDims) : 0);
  if (opt.hands != 1 && opt.hands != 2) throw Error("--hands: 1 or 2");
  if (opt.hands == 2 && !csv)
    throw Error("--hands 2: the second hand is written as left_* columns of a .csv (not .npy)");
  std::unique_ptr<SecondHands> second_hands;
  if (opt.hands == 2)
    second_hands = std::make_unique<SecondHands>(profile, opt.sampler.seed,
                                                 makePenetrationCheck(profile), kPenetrationTess);

  checkWritable(opt.out);
  checkWritable(opt.out + ".json");

  // Both outputs under temporaries until complete; a second signal (which ends the process at
  // once, host/job/interrupt.h) removes them too.
  AtomicFile out(opt.out, /*sync=*/true);
  const UnlinkOnSecondSignal out_guard(out.tempPath());
  AtomicFile record(opt.out + ".json", /*sync=*/true);
  const UnlinkOnSecondSignal record_guard(record.tempPath());
  // A signal stops the run with nothing written (the destructors remove both temporaries).
  auto stopIfAsked = [&](size_t drawn) {
    if (const int sig = interruptSignal())
      throw Interrupted(sig, "stopped by " + signalName(sig) + " after " + std::to_string(drawn) +
                                 " of " + std::to_string(count) + " samples: nothing written (" +
                                 opt.out + " and " + opt.out + ".json as they were)");
  };
  if (csv) {
    std::string header = "id";
    if (sequence) header += ",time_s";
    for (int d = 0; d < kNumDofs; ++d) header += std::string(",") + dofTable()[size_t(d)].name;
    if (shaped)
      for (const ShapeInfo& f : shapeTable()) header += std::string(",") + f.name;
    if (second_hands)
      for (int d = 0; d < kNumDofs; ++d)
        header += std::string(",left_") + dofTable()[size_t(d)].name;
    out.write(header + "\n");
  } else {
    out.write(npyHeader(NpyType::kFloat32, {count, row_floats}));
  }
  SamplerTotals totals;
  std::string rows; // NPY: ids (and times) of named samples, for the record
  std::vector<float> values;
  std::vector<SampleInfo> info;
  std::vector<SecondHand> second; // per sample of the chunk, with --hands 2
  for (size_t first = 0; first < count; first += kChunk) {
    const size_t n = std::min(kChunk, count - first);
    // Rows of row_floats: the DOFs, then the shape factors (the .npy column order).
    values.assign(n * row_floats, 0.0f);
    info.assign(n, SampleInfo());
    second.assign(second_hands ? n : 0, SecondHand());
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n), [&](const tbb::blocked_range<size_t>& r) {
      for (size_t i = r.begin(); i < r.end(); ++i) {
        if (interruptSignal()) return; // the chunk is dropped below
        float* row = &values[i * row_floats];
        info[i] = sampler.draw(first + i, row, shaped ? row + kNumDofs : nullptr);
        if (second_hands)
          second[i] = second_hands->draw(first + i, row,
                                         shaped ? shapedRig(profile, row + kNumDofs) : profile.rig);
      }
    });
    stopIfAsked(first);
    std::string text;
    for (size_t i = 0; i < n; ++i) {
      totals.samples++;
      totals.rejected_draws += rejectedDraws(size_t(info[i].attempts), info[i].unresolved);
      totals.unresolved += info[i].unresolved;
      if (csv) {
        text += info[i].id;
        if (sequence) {
          text += ',';
          appendDouble(text, info[i].time_s);
        }
        for (size_t d = 0; d < row_floats; ++d) {
          text += ',';
          appendFloat(text, values[i * row_floats + d]);
        }
        if (second_hands)
          for (int d = 0; d < kNumDofs; ++d) {
            text += ',';
            appendFloat(text, second[i].dofs[d]);
          }
        text += '\n';
      } else if (named) {
        if (!rows.empty()) rows += ',';
        rows += '[';
        appendJsonString(rows, info[i].id);
        if (sequence) {
          rows += ',';
          appendDouble(rows, info[i].time_s);
        }
        rows += ']';
      }
    }
    if (csv)
      out.write(text);
    else
      out.write(values.data(), values.size() * sizeof(float));
  }
  std::string extra;
  if (npy && named) extra = ",\"rows\":[" + rows + "]";
  if (second_hands)
    extra += ",\"hands\":{\"count\":2,\"seed\":" + std::to_string(opt.sampler.seed) + "}";
  record.write(samplerRecordJson(sampler, totals, extra));
  // Both or neither: both are flushed and fsynced before either is renamed (every write error
  // first), then the record goes in first, then the pose file; if that last rename fails, the
  // record is undone (the old one put back), so no pose file is ever left without its record
  // and nothing that existed before is lost (host/util/file_util.h commitTogether). The record
  // first: even a kill between the two renames never leaves a new pose file beside no record or
  // an older run's record (ids and times of .npy rows are only in the record).
  record.finish();
  out.finish();
  stopIfAsked(count); // a signal during the fsyncs still leaves nothing
  commitTogether(record, out);

  SampleReport report;
  report.samples = totals.samples;
  report.rejected_draws = totals.rejected_draws;
  report.unresolved = totals.unresolved;
  report.record = opt.out + ".json";
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (log && !opt.quiet)
    std::fprintf(log,
                 "handsynth: %zu samples (%s, seed %llu) in %s, %zu draws rejected over %.2f mm "
                 "penetration, %zu unresolved, %.2f s; record %s\n",
                 report.samples, sampleModeName(opt.sampler.mode),
                 static_cast<unsigned long long>(opt.sampler.seed), opt.out.c_str(),
                 report.rejected_draws, opt.sampler.max_penetration_mm, report.unresolved,
                 report.seconds, report.record.c_str());
  return report;
}

} // namespace hs
