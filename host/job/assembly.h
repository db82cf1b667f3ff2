// handsynth: a run's parts, assembled from its description (host/job/run_spec.h): the hand
// (profile and topology), the output sinks, the camera provider (only when a sink wants views),
// the evaluator, and the run's poses (RunPoses: its range, this shard's slice, a source from any
// pose of it on). Assembling checks everything that can be checked before a file is written.
// `generate` assembles with assembleRun; the Synthesizer shares the camera provider factory
// (makeCameraProvider) and the pipeline input (pipelineInput).
#pragma once

#include "host/eval/evaluator_factory.h"
#include "host/job/pipeline.h"
#include "host/job/run_spec.h"
#include "host/job/two_hands.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/poses/pose_source.h"
#include "host/poses/sampler.h"
#include "host/render/camera_provider.h"
#include "host/sinks/output_sink.h"

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

namespace hs {

// The poses of a run: [first, first + n) of the samples or of the pose file, and this shard's
// slice [lo, hi) of them.
class RunPoses {
public:
  RunPoses(const RunSpec& spec, const HandProfile& profile);
  // A source of the slice's poses from pose `from` (lo <= from <= hi) on (a whole run of a pose
  // file: its rows as asked, from the one open of the file).
  std::unique_ptr<PoseSource> open(size_t from);
  // Continuing after `done` poses of the slice an earlier run listed: the sampler's totals are
  // that run's (from its records' draws), not a recount.
  void resumeAfter(size_t done, const PriorRun& prior);

  const PoseSampler* sampler() const { return sampler_.get(); }
  const SamplerTotals& totals() const { return totals_; }
  size_t first = 0, n = 0, lo = 0, hi = 0;

private:
  const RunSpec& spec_;
  const HandProfile& profile_;
  std::unique_ptr<PoseSampler> sampler_;
  std::unique_ptr<PoseSource> initial_; // a pose file opened to count its rows, read first
  SamplerTotals totals_;
};

struct RunParts {
  std::shared_ptr<const HandProfile> profile;
  SharedTopology topo; // built once; the evaluator and the context share it
  std::vector<std::unique_ptr<OutputSink>> sinks;
  std::unique_ptr<CameraProvider> cameras; // null when no sink wants views
  EvaluatorChoice eval;
  std::shared_ptr<const SensorModel> sensor;       // null: ideal
  std::shared_ptr<const ArmModel> arm;             // null: the views see the hand's mesh as it is
  std::shared_ptr<const SecondHands> second_hands; // --hands 2, else null
  // What the sinks know of the run, as far as its description tells (runContext; the run
  // directory's resume state and the poses' shapes and times are the driver's to add).
  RunContext context;
  // The files the sinks write, named for the run record ({shard} for the shard suffix).
  RunFileList files;
};

// Profile, topology, sinks, cameras, evaluator of `spec` (hs::Error naming what is wrong).
RunParts assembleRun(const RunSpec& spec);

// What the sinks know of a run of `profile`'s hand from its first pose `first_index` on: the
// one builder of RunContext (`generate`'s, through assembleRun, and the Synthesizer's).
RunContext runContext(std::shared_ptr<const HandProfile> profile, SharedTopology topo,
                      HandSide hand, const std::string& joint_order, size_t first_index);

// The pipeline's input: the poses of `source` (its first chunk already read into first_chunk,
// so a bad one was refused before anything was written) through `evaluator` into `sinks`.
PipelineInput pipelineInput(const HandProfile& profile, Evaluator& evaluator,
                            const CameraProvider* cameras, const std::vector<OutputSink*>& sinks,
                            HandSide hand, uint64_t side_seed, PoseSource& source,
                            PoseBatch first_chunk, size_t chunk);

} // namespace hs
