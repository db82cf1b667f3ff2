#include "host/poses/array_pose_source.h"

#include "host/poses/pose_io.h"

#include <algorithm>

namespace hs {

namespace {

class ArrayPoseSource final : public PoseSource {
public:
  ArrayPoseSource(std::string origin, PoseBatch all, size_t first_index, size_t clamped)
      : origin_(std::move(origin)), all_(std::move(all)), first_(first_index), clamped_(clamped) {}

  void next(PoseBatch& out, size_t max_poses) override {
    const size_t n = std::min(max_poses, all_.count - read_);
    out.count = n;
    out.values.assign(all_.pose(read_), all_.pose(read_) + n * kNumDofs);
    out.ids.assign(all_.ids.begin() + std::ptrdiff_t(read_),
                   all_.ids.begin() + std::ptrdiff_t(read_ + n));
    if (all_.shapes.empty())
      out.shapes.clear();
    else
      out.shapes.assign(all_.shapes.begin() + std::ptrdiff_t(read_ * kShapeDims),
                        all_.shapes.begin() + std::ptrdiff_t((read_ + n) * kShapeDims));
    out.times.clear();
    out.record_fields.clear();
    read_ += n;
  }
  size_t nextIndex() const override { return first_ + read_; }
  size_t totalHint() const override { return all_.count; }
  bool hasShapes() const override { return !all_.shapes.empty(); }
  size_t clampedCount() const override { return clamped_; }
  const std::string& name() const override { return origin_; }

private:
  std::string origin_;
  PoseBatch all_;
  size_t first_, clamped_, read_ = 0;
};

} // namespace

std::unique_ptr<PoseSource> makeArrayPoseSource(std::string origin, const HandProfile& profile,
                                                const float* poses, size_t count,
                                                const float* shapes, const std::string* ids,
                                                size_t first_index, bool clamp) {
  PoseBatch all;
  all.count = count;
  all.values.assign(poses, poses + count * kNumDofs);
  if (shapes) all.shapes.assign(shapes, shapes + count * kShapeDims);
  all.ids = ids ? std::vector<std::string>(ids, ids + count) : std::vector<std::string>(count);
  const size_t clamped = applyLimits(all, profile, clamp, origin);
  return std::make_unique<ArrayPoseSource>(std::move(origin), std::move(all), first_index, clamped);
}

} // namespace hs
