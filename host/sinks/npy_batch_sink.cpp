// The batched arrays of --mesh npy: vertices.npy and normals.npy (N, V, 3) float32 grow by one
// chunk at a time; faces.npy (F, 3) and part_ids.npy (V,) int32 are the same for every pose.
//
// Durability: vertices.npy and normals.npy are written in place under their final names. Per
// chunk the rows are appended first, then the header is rewritten with the new row count
// (the header is padded to a fixed 128 bytes, so it is rewritten in place), and only then does
// the manifest list the chunk's poses. So after any stop the headers count at least every pose
// the manifest lists, and the files read as valid arrays of those rows; a kill between the row
// append and the header rewrite leaves rows after the header's count, which numpy.load
// ignores. Per-chunk files would need no header rewrite but change the batch layout users read.
#include "host/sinks/sinks.h"
#include "host/util/error.h"
#include "host/util/file_util.h"
#include "host/util/npy.h"

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace hs {

namespace {

constexpr size_t kHeaderBytes = 128; // room for any row count; rewritten in place

// The arrays that grow by a row per pose, and those the same for every pose.
const char* const kRowArrays[] = {"vertices", "normals"};
const char* const kFixedArrays[] = {"faces", "faces_left", "part_ids"};

// A shard's row array: its header, checked to hold `rows` rows of (V, 3) float32 (V equal to
// `vertices` when given).
NpyHeader checkedRows(const std::string& path, size_t rows, size_t vertices) {
  FilePtr f(std::fopen(path.c_str(), "rb"));
  if (!f) throw Error(path + ": cannot read: " + std::strerror(errno));
  std::vector<char> head(kHeaderBytes);
  if (std::fread(head.data(), 1, head.size(), f.get()) != head.size())
    throw Error(path + ": truncated header");
  const NpyHeader h = parseNpyHeader(path, head.data(), head.size(), false);
  if (h.shape.size() != 3 || h.shape[0] < rows || h.shape[2] != 3 ||
      (vertices && h.shape[1] != vertices))
    throw Error(path + ": shape " + npyShapeText(h.shape) + ", expected at least " +
                std::to_string(rows) + " rows of the run's vertices");
  const unsigned long long need = h.data_offset + rows * h.shape[1] * 3 * sizeof(float);
  if (fileSizeOrZero(path) < need)
    throw Error(path + ": truncated: " + std::to_string(fileSizeOrZero(path)) + " bytes, " +
                std::to_string(need) + " needed for its " + std::to_string(rows) + " poses");
  return h;
}

class NpyBatchSink final : public OutputSink {
public:
  void listFiles(const RunContext& run, RunFileList& out) const override {
    for (const char* f : {"vertices", "normals", "faces", "part_ids"})
      out.batch.push_back(run.names.batch(f));
    if (run.hand != HandSide::kRight) out.batch.push_back(run.names.batch("faces_left"));
  }
  void checkShards(const std::vector<ShardOutput>& shards) const override {
    size_t vertices = 0;
    for (const ShardOutput& s : shards)
      for (const char* stem : kRowArrays)
        vertices = checkedRows(s.dir + "/" + s.names.batch(stem), s.poses, vertices).shape[1];
    for (const char* stem : {"faces", "part_ids"}) {
      const std::string path = shards[0].dir + "/" + shards[0].names.batch(stem);
      if (fileSizeOrZero(path) == 0) throw Error(path + ": missing");
    }
  }
  void mergeShards(const std::vector<ShardOutput>& shards, const std::string& out_dir,
                   std::vector<std::string>& written) const override {
    // Row arrays: every shard's rows under one header; the others as the first shard's.
    size_t poses = 0;
    for (const ShardOutput& s : shards) poses += s.poses;
    const RunNames whole;
    for (const char* stem : kRowArrays) {
      size_t vertices = 0;
      AtomicFile file(out_dir + "/" + whole.batch(stem), /*sync=*/true);
      for (const ShardOutput& s : shards) {
        const std::string path = s.dir + "/" + s.names.batch(stem);
        const NpyHeader h = checkedRows(path, s.poses, vertices);
        if (!vertices)
          file.write(npyHeader(NpyType::kFloat32, {poses, h.shape[1], 3}, kHeaderBytes));
        vertices = h.shape[1];
        copyFileBytes(path, h.data_offset, s.poses * vertices * 3 * sizeof(float), file);
      }
      file.commit();
      written.push_back(file.path());
    }
    for (const char* stem : kFixedArrays) {
      const std::string path = shards[0].dir + "/" + shards[0].names.batch(stem);
      if (fileSizeOrZero(path) == 0) continue; // faces_left: only with left hands
      AtomicFile file(out_dir + "/" + whole.batch(stem), /*sync=*/true);
      file.write(readFile(path));
      file.commit();
      written.push_back(file.path());
    }
  }
  void begin(const RunContext& run) override {
    run_ = run;
    const Topology& topo = *run.topo;
    std::vector<int32_t> faces(topo.indices.begin(), topo.indices.end());
    const RunNames& n = run.names;
    writeNpy(run.out_dir + "/" + n.batch("faces"), NpyType::kInt32, {topo.triangle_count, 3},
             faces.data());
    if (run.hand != HandSide::kRight) { // a left hand's rows: the triangles wound the other way
      std::vector<int32_t> left(topo.indices_mirrored.begin(), topo.indices_mirrored.end());
      writeNpy(run.out_dir + "/" + n.batch("faces_left"), NpyType::kInt32, {topo.triangle_count, 3},
               left.data());
    }
    std::vector<int32_t> parts(topo.part_ids.begin(), topo.part_ids.end());
    writeNpy(run.out_dir + "/" + n.batch("part_ids"), NpyType::kInt32, {topo.vertex_count},
             parts.data());
    const std::string vertices = run.out_dir + "/" + n.batch("vertices"),
                      normals = run.out_dir + "/" + n.batch("normals");
    if (run.resume_poses > 0) {
      // Resumed: keep the header and the rows of the poses already listed.
      rows_ = run.resume_poses;
      const size_t keep = kHeaderBytes + rows_ * rowBytes();
      positions_ = std::make_unique<AppendFile>(vertices, keep);
      normals_ = std::make_unique<AppendFile>(normals, keep);
      positions_->writeAt(0, header().data(), kHeaderBytes);
      normals_->writeAt(0, header().data(), kHeaderBytes);
    } else {
      positions_ = std::make_unique<AppendFile>(vertices);
      normals_ = std::make_unique<AppendFile>(normals);
      positions_->append(header());
      normals_->append(header());
    }
  }

  void writePose(const PoseResult& pose, PoseFiles& files) override {
    // The merged run's names (a shard's own arrays carry its suffix; `handsynth merge` joins
    // them into these).
    files.add("vertices", "vertices.npy", false);
    files.add("normals", "normals.npy", false);
    files.add("faces", pose.left ? "faces_left.npy" : "faces.npy", false);
    files.fields.emplace_back("npy_row", std::to_string(pose.index - run_.first_index));
  }

  void appendChunk(const ChunkResult& chunk, const std::vector<PoseFiles>&) override {
    const size_t bytes = chunk.count * rowBytes();
    positions_->append(chunk.positions, bytes);
    normals_->append(chunk.normals, bytes);
    rows_ += chunk.count;
    const std::string h = header();
    positions_->writeAt(0, h.data(), h.size());
    normals_->writeAt(0, h.data(), h.size());
  }

  void finish(SinkTotals& totals) override {
    if (!positions_) return;
    positions_->close();
    normals_->close();
    for (const char* f : {"vertices", "normals", "faces", "part_ids"})
      totals.addFile(run_.out_dir + "/" + run_.names.batch(f));
    if (run_.hand != HandSide::kRight)
      totals.addFile(run_.out_dir + "/" + run_.names.batch("faces_left"));
  }

private:
  size_t rowBytes() const { return run_.topo->vertex_count * 3 * sizeof(float); }
  std::string header() const {
    std::string h = npyHeader(NpyType::kFloat32, {rows_, run_.topo->vertex_count, 3}, kHeaderBytes);
    // Rewritten in place: a longer header would overwrite the first row.
    if (h.size() != kHeaderBytes)
      throw std::logic_error("npy header grew past " + std::to_string(kHeaderBytes) + " bytes");
    return h;
  }

  RunContext run_;
  std::unique_ptr<AppendFile> positions_, normals_;
  size_t rows_ = 0;
};

} // namespace

std::unique_ptr<OutputSink> makeNpyBatchSink() {
  return std::make_unique<NpyBatchSink>();
}

} // namespace hs
