// handsynth command line: dofs, info, devices, generate, sample, section.
#include "host/eval/cl_evaluator.h"
#include "host/eval/evaluator_factory.h"
#include "host/eval/posed_mesh.h"
#include "host/io/exr_io.h"
#include "host/io/png.h"
#include "host/job/generate.h"
#include "host/job/interrupt.h"
#include "host/job/merge.h"
#include "host/job/process.h"
#include "host/job/sample.h"
#include "host/model/dofs.h"
#include "host/model/profile.h"
#include "host/model/topology.h"
#include "host/render/arm.h"
#include "host/render/background.h"
#include "host/render/camera.h"
#include "host/render/keypoints.h"
#include "host/render/sampled_cameras.h"
#include "host/render/scene_object.h"
#include "host/render/section.h"
#include "host/sensor/sensor.h"
#include "host/util/data_dir.h"
#include "host/util/error.h"
#include "host/util/file_util.h"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <array>
#include <cassert>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <limits>
#include <set>
#include <string>
#include <vector>

namespace {

int printDofs(const std::string& profile_name) {
  hs::HandProfile prof = hs::loadProfile(profile_name);
  std::printf("# profile: %s (%s)\n", prof.name.c_str(), prof.origin.c_str());
  std::printf("%-3s %-18s %-4s %9s %9s %9s\n", "#", "name", "unit", "rest", "min", "max");
  for (int i = 0; i < hs::kNumDofs; ++i) {
    const hs::DofInfo& d = hs::dofTable()[i];
    std::printf("%-3d %-18s %-4s %9.3f %9.3f %9.3f\n", i, d.name, hs::unitName(d.unit),
                prof.rest[i], prof.limits[i].lo, prof.limits[i].hi);
  }
  if (!prof.coupled.empty()) {
    std::printf("# coupled limits: a DOF's max by another DOF's value, points (value, max), "
                "linear between, constant beyond; its own max still applies\n");
    for (const hs::CoupledLimit& c : prof.coupled) {
      std::printf("%-3s %-18s max by %s:", "#", hs::dofTable()[size_t(c.dof)].name,
                  hs::dofTable()[size_t(c.by)].name);
      for (const auto& [x, y] : c.points) std::printf(" (%g, %g)", double(x), double(y));
      std::printf("\n");
    }
  }
  return 0;
}

int printInfo(int tess, const std::string& profile_name) {
  const hs::HandProfile prof = hs::loadProfile(profile_name);
  hs::Topology topo = hs::buildTopology(tess, prof.rig);
  std::printf("profile %s, tessellation T = %d (%d x %d samples per patch)\n", prof.name.c_str(),
              tess, topo.grid, topo.grid);
  std::printf("patches  %zu (of %d control-net slots)\n", topo.patches.size(), HS_NUM_PATCHES);
  std::printf("vertices %zu\n", topo.vertex_count);
  std::printf("faces    %zu\n", topo.triangle_count);
  std::printf("joints   %d (MediaPipe order)\n", HS_NUM_JOINTS);
  std::printf("data     %s (%s)\n", hs::dataDir().c_str(), hs::dataDirOrigin());
  std::printf("version  %s\n", HANDSYNTH_VERSION);
  std::printf("\npart id table (0 = background):\n");
  const auto& parts = hs::partNames();
  for (size_t i = 0; i < parts.size(); ++i) std::printf("%3zu  %s\n", i, parts[i].c_str());
  std::printf("%3u  background surface (generate --background)\n", hs::backgroundPartId());
  std::printf("%3u  object (generate --object)\n", hs::objectPartId());
  std::printf("\npatch table:\n%3s  %-20s %-6s %4s %4s %4s %4s\n", "#", "bone", "side", "from",
              "to", "part", "slot");
  for (size_t p = 0; p < topo.patches.size(); ++p) {
    const hs::PatchInfo& info = topo.patches[p];
    std::printf("%3zu  %-20s %-6s %4d %4d %4d %4d\n", p, info.bone.c_str(), info.side, info.from,
                info.to, info.part, info.slot);
  }
  return 0;
}

// Cross-sections z = const of the rest hands of one or two profiles, drawn into a PNG, with the
// palm's groove measure between the index and little knuckles for each.
struct SectionOptions {
  std::string out, profile = "default", compare;
  std::vector<double> z = {-20, -40};
  int tess = 16;
  double scale = 4.0;
};

int writeSections(const SectionOptions& opt) {
  std::vector<std::vector<hs::SectionSegment>> sections;
  std::vector<std::array<uint8_t, 3>> colours;
  const std::array<uint8_t, 3> palette[2] = {{255, 220, 80}, {90, 200, 255}};
  std::vector<std::string> names = {opt.profile};
  if (!opt.compare.empty()) names.push_back(opt.compare);
  for (size_t k = 0; k < names.size(); ++k) {
    const hs::HandProfile prof = hs::loadProfile(names[k]);
    const hs::Topology topo = hs::buildTopology(opt.tess, prof.rig);
    const hs::PosedBatch hand = hs::posedMesh(prof, topo, prof.rest.data());
    const hs::MeshView mesh{hand.positions.data(), hand.normals.data(), topo.part_ids.data(),
                            topo.vertex_count,     topo.indices.data(), topo.triangle_count};
    for (double z : opt.z) {
      sections.push_back(hs::crossSection(mesh, z));
      colours.push_back(palette[k]);
      const double x_lo = prof.rig.root[1][0], x_hi = prof.rig.root[4][0];
      std::printf("%-12s z = %7.2f mm: %5zu segments, deepest groove between the index and "
                  "little knuckles %.2f mm (back), palm hollow %.2f mm\n",
                  prof.name.c_str(), z, sections.back().size(),
                  hs::deepestGroove(sections.back(), x_lo, x_hi, 8.0, hs::Outline::kUpper),
                  hs::palmarHollow(sections.back(), x_lo, x_hi));
    }
  }
  hs::writePng(opt.out, hs::drawSections(sections, colours, 600, 400, opt.scale, -10.0, -3.0));
  std::printf("wrote %s (yellow: %s%s%s)\n", opt.out.c_str(), opt.profile.c_str(),
              opt.compare.empty() ? "" : ", blue: ", opt.compare.c_str());
  return 0;
}

int printDevices() {
  if (!hs::openClBuiltIn()) {
    std::printf("this handsynth was built without OpenCL (HANDSYNTH_WITH_OPENCL=OFF); 'auto' "
                "uses oneTBB\n");
    return 0;
  }
  std::vector<hs::ClDeviceInfo> devices = hs::listClDevices();
  if (devices.empty()) {
    std::printf("no OpenCL platform or device found; 'auto' uses oneTBB\n");
    return 0;
  }
  int pick = hs::defaultClDevice();
  std::printf("%-3s %-28s %-40s %-5s %3s %6s %6s\n", "#", "platform", "device", "type", "CU",
              "vecf", "natf");
  for (const hs::ClDeviceInfo& d : devices)
    std::printf("%-3d %-28s %-40s %-5s %3u %6u %6u%s\n", d.index, d.platform.c_str(),
                d.name.c_str(), d.type.c_str(), d.compute_units, d.vector_width_float,
                d.native_width_float, d.index == pick ? "  <- auto" : "");
  if (pick >= int(devices.size()))
    std::printf("HANDSYNTH_CL_DEVICE=%d names no device: 'auto' falls back to oneTBB\n", pick);
  return 0;
}

void printSummary(const hs::GenerateReport& r, const std::string& out_dir) {
  double total = r.read_s + r.compute_s + r.write_s + r.record_s;
  auto share = [&](double x) { return total > 0 ? 100.0 * x / total : 0.0; };
  std::fprintf(stderr,
               "handsynth: %zu poses, %zu files, %.1f MB in %s, %.2f s, %.0f poses/s (%s)\n"
               "handsynth: stage time shares: read %.0f%%, compute %.0f%%, rasterize+write "
               "%.0f%%, record %.0f%%\n",
               r.poses, r.files, double(r.bytes) / 1e6, out_dir.c_str(), r.seconds,
               r.seconds > 0 ? double(r.poses) / r.seconds : 0.0, r.backend.c_str(),
               share(r.read_s), share(r.compute_s), share(r.write_s), share(r.record_s));
}

// A flag that takes one of the library's names (CLI11 names the valid ones in its message).
CLI::Validator oneOf(std::vector<std::string> names) {
  return CLI::IsMember(std::move(names));
}

// The library's names for a help text: "a (note), b, c<last>d"; `notes` annotate some of them.
std::string choices(const std::vector<std::string>& names, const char* last,
                    const std::vector<std::pair<std::string, std::string>>& notes = {}) {
  for ([[maybe_unused]] const auto& note : notes)
    assert(std::find(names.begin(), names.end(), note.first) != names.end());
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i) out += i + 1 == names.size() ? last : ", ";
    out += names[i];
    for (const auto& [name, note] : notes)
      if (name == names[i]) out += " (" + note + ")";
  }
  return out;
}

// Every integer flag: decimal digits only, lo..hi. CLI11 alone converts with strtoull/strtoll
// in base 0, unchecked for overflow: "-1" in an unsigned flag becomes 2^64 - 1,
// 18446744073709551616 is clamped to it, and " 5", "+5", "0x10" and "010" (= 8) pass. As a
// transform (a check's validator may not change the text) it runs before that conversion and
// hands it the digits without leading zeros ("010" is 10): CLI11 converts the number checked. Its
// messages read as CLI::Range's ("--chunk: Value -1 not in range 1 to 65536").
CLI::Validator wholeNumber(uint64_t lo, uint64_t hi) {
  const std::string range = std::to_string(lo) + " to " + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, range](std::string& text) -> std::string {
        const bool digits =
            !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        const bool negative = text.size() > 1 && text[0] == '-' &&
                              text.find_first_not_of("0123456789", 1) == std::string::npos;
        if (negative) return "Value " + text + " not in range " + range;
        if (!digits)
          return "Value '" + text + "' is not a whole number (decimal digits only, " + range + ")";
        errno = 0;
        const unsigned long long v = std::strtoull(text.c_str(), nullptr, 10);
        if (errno == ERANGE || v < lo || v > hi) return "Value " + text + " not in range " + range;
        text = std::to_string(v);
        return std::string();
      },
      "UINT in [" + std::to_string(lo) + " - " + std::to_string(hi) + "]");
}
constexpr uint64_t kAnySeed = std::numeric_limits<uint64_t>::max();

// The sampler's flags (handsynth sample, and generate --sample). Weights "fist:2,open:1".
struct SamplerFlags {
  hs::SamplerOptions opt;
  std::string weights;
  CLI::Option* weights_opt = nullptr;
  std::string shapes = hs::shapeModeName(hs::ShapeMode::kMean);
  hs::ShapeMode shapeMode() const { return hs::parseShapeMode(shapes); }
  // Each flag and the modes that use it ("" = every mode).
  std::vector<std::pair<CLI::Option*, std::string>> flags;

  // A flag given where nothing would read it is an error, not a silent no-op.
  void check(const std::string& mode, bool sampling) const {
    for (const auto& [flag, modes] : flags) {
      if (flag->count() == 0) continue;
      if (!sampling)
        throw hs::Error(flag->get_name() + ": a sampler flag; give --sample MODE, or drop it");
      if (!modes.empty() && modes.find(mode) == std::string::npos)
        throw hs::Error(flag->get_name() + ": not used by --mode " + mode + " (only " + modes +
                        ")");
    }
  }
};

void addSamplerFlags(CLI::App* app, SamplerFlags& f) {
  auto add = [&](CLI::Option* option, const char* modes) { f.flags.emplace_back(option, modes); };
  add(app->add_option("--count", f.opt.count, "Number of samples (default 1000)")
          ->transform(wholeNumber(1, uint64_t(1) << 40)),
      "");
  add(app->add_option("--seed", f.opt.seed, "Random seed (default 0)")
          ->transform(wholeNumber(0, kAnySeed)),
      "");
  add(app->add_option("--rotation", f.opt.rotation_deg,
                      "Global rotation range: rot_x, rot_y, rot_z uniform in +-DEG (default 30)")
          ->check(CLI::Range(0.0, 180.0)),
      "");
  add(app->add_option("--translation", f.opt.translation_mm,
                      "Global translation range: tx, ty, tz uniform in +-MM (default 0)")
          ->check(CLI::Range(0.0, 2000.0)),
      "");
  add(app->add_option("--dip-ratio", f.opt.dip_pip_ratio, "prior: DIP = ratio x PIP (default 2/3)")
          ->check(CLI::Range(0.0, 2.0)),
      "prior");
  add(app->add_option("--dip-noise", f.opt.dip_noise_deg, "prior: DIP noise +-DEG (default 5)")
          ->check(CLI::Range(0.0, 90.0)),
      "prior");
  add(app->add_option("--mcp-correlation", f.opt.mcp_correlation,
                      "prior: correlation of neighbouring MCP flexions, [0, 1) (default 0.6)")
          ->check(CLI::Range(0.0, 0.999)),
      "prior");
  add(app->add_option("--gestures", f.opt.gestures_path,
                      "gestures/sequence: gesture file (default data/gestures.csv)"),
      "gestures, sequence");
  f.weights_opt =
      app->add_option("--weights", f.weights, "gestures/sequence: weights, e.g. fist:2,open:1");
  add(f.weights_opt, "gestures, sequence");
  add(app->add_option("--noise", f.opt.noise_deg,
                      "gestures/sequence: per-DOF noise +-DEG (default 5)")
          ->check(CLI::Range(0.0, 90.0)),
      "gestures, sequence");
  add(app->add_option("--frames", f.opt.frames,
                      "sequence: frames per sequence (default 30; --count a multiple of it)")
          ->transform(wholeNumber(1, 100000)),
      "sequence");
  add(app->add_option("--fps", f.opt.fps, "sequence: frames per second (default 30)")
          ->check(CLI::Range(0.001, 10000.0)),
      "sequence");
  add(app->add_option("--max-penetration", f.opt.max_penetration_mm,
                      "Redraw poses with a finger deeper than MM in another finger or the palm "
                      "(default 1; 0 = no check)")
          ->check(CLI::Range(0.0, 1000.0)),
      "");
  add(app->add_option("--attempts", f.opt.max_attempts, "Draws per sample at most (default 32)")
          ->transform(wholeNumber(1, 4096)),
      "");
  add(app->add_option("--shapes", f.shapes,
                      "Hand shapes: " +
                          choices(hs::shapeModeNames(), " or ",
                                  {{"mean", "default, the profile"},
                                   {"sample", "a shape per sample from the population spread, "
                                              "docs/hand-model.md"}}))
          ->check(oneOf(hs::shapeModeNames())),
      "");
}

// "fist:2,open:1" -> [(fist, 2), (open, 1)]; not given: {} (every gesture weight 1). An empty
// list or entry (",", a trailing comma), a blank before a weight and a name given twice are
// errors naming the flag and the text.
std::vector<std::pair<std::string, double>> parseWeights(const SamplerFlags& flags) {
  std::vector<std::pair<std::string, double>> out;
  if (flags.weights_opt->count() == 0) return out;
  const std::string& text = flags.weights;
  if (text.empty()) throw hs::Error("--weights: empty (expected NAME:WEIGHT,...)");
  std::set<std::string> names;
  for (size_t start = 0;;) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    const std::string item = text.substr(start, comma - start);
    if (item.empty())
      throw hs::Error("--weights: '" + text + "': an empty entry (a comma too many)");
    const size_t colon = item.rfind(':');
    const char* number = colon == std::string::npos ? nullptr : item.c_str() + colon + 1;
    char* end = nullptr;
    const double w = number ? std::strtod(number, &end) : 0;
    if (!number || colon == 0 || end == number || *end ||
        std::isspace(static_cast<unsigned char>(*number)))
      throw hs::Error("--weights: '" + item + "': expected NAME:WEIGHT");
    const std::string name = item.substr(0, colon);
    if (!names.insert(name).second)
      throw hs::Error("--weights: '" + text + "': gesture '" + name + "' given twice");
    out.emplace_back(name, w);
    if (comma == text.size()) break;
    start = comma + 1;
  }
  return out;
}

} // namespace

int main(int argc, char** argv) {
  CLI::App app{"handsynth: synthesize hand poses as NURBS surfaces, meshes and images"};
  app.require_subcommand(1);

  std::string dofs_profile = "default";
  CLI::App* dofs = app.add_subcommand(
      "dofs", "List every DOF with unit, rest value and limits, and the coupled limits");
  dofs->add_option("--profile", dofs_profile, "Hand profile name (default, paper) or .json path");

  int info_tess = hs::kDefaultTess;
  CLI::App* info = app.add_subcommand("info", "Print vertex, face and patch counts, part ids");
  info->add_option("--tess", info_tess, "Quads per patch side")
      ->transform(wholeNumber(hs::kMinTess, hs::kMaxTess));
  std::string info_profile = "default";
  info->add_option("--profile", info_profile, "Hand profile name (default, paper) or .json path");

  app.add_subcommand("devices", "List OpenCL platforms and devices, and the one 'auto' takes");

  SectionOptions sec;
  CLI::App* section =
      app.add_subcommand("section", "Draw cross-sections z = const of the rest hand into a PNG");
  section->add_option("--out", sec.out, "PNG file to write")->required();
  section->add_option("--profile", sec.profile, "Hand profile name or .json path (yellow)");
  section->add_option("--compare", sec.compare, "A second profile drawn over it (blue)");
  section->add_option("--z", sec.z, "Section planes, mm (comma list)")->delimiter(',');
  section->add_option("--tess", sec.tess, "Quads per patch side")
      ->transform(wholeNumber(hs::kMinTess, hs::kMaxTess));
  section->add_option("--scale", sec.scale, "Pixels per mm")->check(CLI::Range(0.5, 40.0));

  hs::RunSpec gen;
  int threads = 0;
  std::string backend = "auto", mesh_format = "ply", maps = "exr", size = "256x256";
  std::string codec = hs::exrCodecName(hs::kDefaultExrCodec);
  CLI::App* generate =
      app.add_subcommand("generate", "Poses -> meshes, maps, control nets, manifest");
  std::string gen_sample;
  SamplerFlags gen_sampler;
  CLI::Option* gen_poses =
      generate->add_option("--poses", gen.poses_path, "Pose file (.csv or .npy)");
  CLI::Option* gen_sample_opt =
      generate
          ->add_option("--sample", gen_sample,
                       "Draw the poses instead: " + choices(hs::sampleModeNames(), " or ") +
                           " (the sampler's flags as for 'sample')")
          ->check(oneOf(hs::sampleModeNames()));
  gen_poses->excludes(gen_sample_opt);
  generate->require_option(1, 0);
  addSamplerFlags(generate, gen_sampler);
  generate->add_option("--out", gen.out_dir, "Output directory (created if missing)")
      ->required()
      ->check([](const std::string& dir) {
        return dir.empty() ? std::string("empty path (name a directory)") : std::string();
      });
  generate->add_option("--profile", gen.profile, "Hand profile name (default, paper) or .json");
  generate->add_option("--tess", gen.tess, "Quads per patch side (2..64, default 8)")
      ->transform(wholeNumber(hs::kMinTess, hs::kMaxTess));
  generate
      ->add_option("--mesh", mesh_format, "Mesh output: " + choices(hs::meshFormatNames(), " or "))
      ->check(oneOf(hs::meshFormatNames()));
  generate
      ->add_option("--maps", maps,
                   "Maps, a comma list: " +
                       choices(hs::mapFormatNames(), ", ",
                               {{"exr", "default: depth, normals, parts"},
                                {"png16", "16-bit depth in mm"},
                                {"depth-exr", "the depth alone as channel Y, for OpenCV and "
                                              "other image readers"}}) +
                       "; or none")
      ->check([](const std::string& text) {
        try {
          hs::OutputOptions scratch;
          hs::parseMapFormats(text, scratch);
          return std::string();
        } catch (const hs::Error& e) {
          return std::string(e.what());
        }
      });
  std::string sensor = "ideal";
  generate->add_option("--sensor", sensor,
                       "Depth sensor model applied to every view: a name in the data "
                       "directory's sensors/ (ideal: the default, none; kinect-v1, "
                       "kinect-azure, realsense-d435, nguyen) or a sensor JSON file "
                       "(docs/sensors.md); written beside the clean depth");
  CLI::Option* sensor_seed_opt =
      generate
          ->add_option("--sensor-seed", gen.sensor_seed,
                       "Seed of the sensor's noise and the background's and object's "
                       "placement (default: --seed, or 0)")
          ->transform(wholeNumber(0, kAnySeed));
  std::string background = "none";
  generate->add_option("--background", background,
                       "A surface behind or under the hand in every view: none (default), plane, "
                       "wall, table, or a background JSON file (a rule and its ranges; "
                       "docs/sensors.md)");
  std::string object = "none";
  generate
      ->add_option("--object", object,
                   "An object in every pose's scene: none (default), sphere, cylinder, box, "
                   "capsule or mixed (one drawn per pose), of sampled size, against the palm, "
                   "in front of it or beside the hand (docs/scenes.md); the views see it")
      ->check(oneOf(hs::objectKindNames()));
  generate
      ->add_option("--hands", gen.hands,
                   "1 (default) or 2: a second hand, a left one, beside every pose's right hand "
                   "(facing, stacked, side by side or crossing it; docs/scenes.md)")
      ->check(CLI::Range(1, 2));
  generate->add_flag("--grasp", gen.grasp,
                     "With --object: open each pose's fingers, put the object against the palm "
                     "and close every finger until it touches it (docs/scenes.md); the manifest's "
                     "dofs are the closed poses");
  std::string arm = "auto";
  generate
      ->add_option("--arm", arm,
                   "The arm in the views: long (the forearm continued out of the frame), stub "
                   "(the profile's forearm and its end dome) or auto (default: long with --views, "
                   "stub with presets and camera files); meshes keep the profile's forearm")
      ->check(oneOf(hs::armNames()));
  generate->add_option("--camera", gen.view.cameras,
                       "Camera preset (" + choices(hs::cameraPresetNames(), ", ") +
                           "), 'all', a comma list, or a camera JSON file");
  generate->add_option("--size", size, "Map size WxH (default 256x256)")
      ->check([](const std::string& text) {
        try {
          hs::parseImageSize(text);
          return std::string();
        } catch (const hs::Error& e) {
          return std::string(e.what());
        }
      });
  generate
      ->add_option("--exr-compression", codec, "EXR codec: " + choices(hs::exrCodecNames(), ", "))
      ->check(oneOf(hs::exrCodecNames()));
  generate
      ->add_option("--exr-zip-level", gen.outputs.exr_zip_level,
                   "zlib level of the zip and zips codecs, 1 (fastest) .. 9 (smallest); default 3")
      ->transform(wholeNumber(1, 9));
  generate->add_flag("--float-normals", gen.outputs.float_normals,
                     "Normals as FLOAT (default HALF)");
  generate->add_flag("--geometry-image", gen.outputs.geometry_image,
                     "Also write the mesh as an EXR geometry image per pose");
  generate->add_flag("--preview", gen.outputs.preview,
                     "Also write PNG previews and a contact sheet");
  generate->add_flag("--preview-keypoints", gen.outputs.preview_keypoints,
                     "Also write a PNG preview of every view with the 2-D keypoints and skeleton "
                     "drawn (visible: filled, occluded: hollow)");
  generate->add_option("--threads", threads, "Worker threads (0 = all cores, at most 1024)")
      ->transform(wholeNumber(0, 1024));
  generate->add_option("--chunk", gen.chunk, "Poses per pipeline chunk (1..65536, default 64)")
      ->transform(wholeNumber(1, 65536));
  generate->add_flag("--clamp", gen.rows.clamp,
                     "Clamp values outside the joint limits (else: error)");
  generate->add_flag("--controlnets", gen.outputs.controlnets,
                     "Also write controlnets/<index>.json");
  generate
      ->add_option("--backend", backend,
                   choices(hs::backendNames(), ", ", {{"auto", "OpenCL if usable, else oneTBB"}}))
      ->check(oneOf(hs::backendNames()));
  generate
      ->add_option("--cl-device", gen.cl_device,
                   "OpenCL device index (see 'handsynth devices'; default "
                   "$HANDSYNTH_CL_DEVICE or 0)")
      ->transform(wholeNumber(0, 1023));
  generate->add_flag("--quiet", gen.quiet, "No progress and no summary on stderr");
  std::string shard;
  CLI::Option* shard_opt =
      generate->add_option("--shard", shard,
                           "I/N: make slice I (0-based) of N of the poses, with its own manifest "
                           "and lock; 'slurm': I and N from SLURM_ARRAY_TASK_ID/COUNT");
  generate
      ->add_option("--format", gen.rows.format,
                   "Pose file format: " + choices(hs::poseFormatNames(), " or ") +
                       " (default: from the extension; needed for --poses -, standard input)")
      ->check(oneOf(hs::poseFormatNames()));
  bool fsync_all = false;
  generate->add_flag("--fsync", fsync_all,
                     "fsync every file before its rename and its directory after (power-cut "
                     "safe per pose; slower). Default: the manifest, arrays and records only");
  generate->add_flag("--allow-duplicate-ids", gen.rows.allow_duplicate_ids,
                     "Accept CSV rows that share an id (else an error naming both rows)");
  CLI::Option* resume_opt = generate->add_flag(
      "--resume", gen.resume, "Continue the run in --out after its last complete pose");
  generate
      ->add_flag("--overwrite", gen.overwrite,
                 "Replace the run --out holds (its listed files and leftovers are removed)")
      ->excludes(resume_opt);
  CLI::Option* camera_opt = generate->get_option("--camera");
  CLI::Option* views_opt =
      generate->add_option("--views", gen.view.views, "Sampled cameras: K views per pose (1..256)")
          ->transform(wholeNumber(1, 256));
  views_opt->excludes(camera_opt);
  CLI::Option* setup_opt =
      generate
          ->add_option("--camera-setup", gen.view.setup,
                       "With --views: " +
                           choices(hs::SampledCameras::setupNames(), ", ", {{"sphere", "default"}}))
          ->check(oneOf(hs::SampledCameras::setupNames()));
  CLI::Option* fit_opt =
      generate
          ->add_option("--fit", gen.view.fit,
                       "With --views: frame each view so the keypoints span this fraction of "
                       "min(W, H) (0 = off)")
          ->check(CLI::Range(0.0, 1.0));
  CLI::Option* camseed_opt = generate
                                 ->add_option("--camera-seed", gen.view.camera_seed,
                                              "With --views: seed (default: --seed, or 0)")
                                 ->transform(wholeNumber(0, kAnySeed));
  CLI::Option* minpx_opt =
      generate
          ->add_option("--min-pixels", gen.view.min_pixels,
                       "With --views: redraw views whose keypoints span fewer pixels (default 0)")
          ->check(CLI::Range(0.0, 65536.0));
  for (CLI::Option* o : {setup_opt, fit_opt, camseed_opt, minpx_opt}) o->needs(views_opt);
  generate
      ->add_option("--joint-order", gen.joint_order,
                   "Order of the written keypoints: " +
                       choices(hs::jointOrderNames(), ", ",
                               {{"mediapipe21", "default"}, {"ho3d21", "MANO 16 + tips"}}))
      ->check(oneOf(hs::jointOrderNames()));
  std::string hand = "right";
  generate
      ->add_option("--hand", hand,
                   choices(hs::handSideNames(), ", or ",
                           {{"right", "default"},
                            {"left", "the right hand mirrored in x"},
                            {"both", "per pose"}}))
      ->check(oneOf(hs::handSideNames()));

  hs::SampleJobOptions samp;
  std::string samp_mode = hs::sampleModeName(hs::SampleMode::kPrior);
  SamplerFlags samp_flags;
  CLI::App* sample =
      app.add_subcommand("sample", "Draw poses (" + choices(hs::sampleModeNames(), ", ") +
                                       ") into a .csv or .npy pose file");
  sample->add_option("--out", samp.out, "Pose file to write (.csv or .npy)")->required();
  sample
      ->add_option("--mode", samp_mode,
                   choices(hs::sampleModeNames(), " or ", {{"prior", "default"}}))
      ->check(oneOf(hs::sampleModeNames()));
  sample->add_option("--profile", samp.profile, "Hand profile name or .json path");
  sample->add_option("--threads", threads, "Worker threads (0 = all cores, at most 1024)")
      ->transform(wholeNumber(0, 1024));
  sample->add_flag("--quiet", samp.quiet, "No summary on stderr");
  sample
      ->add_option("--hands", samp.hands,
                   "1 (default) or 2: also a second hand per sample, as generate --hands 2 draws "
                   "it, in left_* columns (.csv only; docs/scenes.md)")
      ->check(CLI::Range(1, 2));
  addSamplerFlags(sample, samp_flags);

  std::vector<std::string> merge_dirs;
  std::string merge_out;
  CLI::App* merge = app.add_subcommand(
      "merge", "Join the shards of a run (generate --shard) into the outputs of a single run");
  merge->add_option("dirs", merge_dirs, "The shards' output directories")->required();
  merge->add_option("--out", merge_out, "Where the merged run goes (default: the first DIR)");
  std::vector<std::string> status_dirs;
  CLI::App* status =
      app.add_subcommand("status", "Per shard of a run: poses done, missing, complete");
  status->add_option("dirs", status_dirs, "The shards' output directories")->required();

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help is a "parse error" with exit code 0; every real one is bad input: exit 1.
    int code = app.exit(e);
    return code == 0 ? 0 : 1;
  }

  hs::installInterruptHandlers(); // SIGINT/TERM/HUP end a run cleanly; SIGPIPE is ignored
  try {
    if (*dofs) return printDofs(dofs_profile);
    if (*info) return printInfo(info_tess, info_profile);
    if (app.got_subcommand("devices")) {
      hs::ProcessSettings process(0); // PoCL's environment sanitized before it starts
      for (const std::string& note : process.notices())
        std::fprintf(stderr, "handsynth: note: %s\n", note.c_str());
      return printDevices();
    }
    if (*section) return writeSections(sec);
    if (*merge) {
      hs::runMerge(merge_dirs, merge_out, stderr);
      return 0;
    }
    if (*status) {
      hs::printStatus(status_dirs, stdout);
      return 0;
    }
    if (*sample) {
      samp_flags.check(samp_mode, true);
      samp.sampler = samp_flags.opt;
      samp.sampler.mode = hs::parseSampleMode(samp_mode);
      samp.sampler.weights = parseWeights(samp_flags);
      samp.sampler.shapes = samp_flags.shapeMode();
      hs::ProcessSettings process(threads);
      for (const std::string& note : process.notices())
        std::fprintf(stderr, "handsynth: note: %s\n", note.c_str());
      hs::runSample(samp, stderr);
      return 0;
    }
    if (*generate) {
      gen_sampler.check(gen_sample, !gen_sample.empty());
      if (camseed_opt->count() == 0) gen.view.camera_seed = gen_sampler.opt.seed;
      gen.hand = hs::parseHandSide(hand);
      if (!gen_sample.empty()) {
        gen.sample = gen_sampler.opt;
        gen.sample->mode = hs::parseSampleMode(gen_sample);
        gen.sample->weights = parseWeights(gen_sampler);
        gen.sample->shapes = gen_sampler.shapeMode();
      }
      gen.outputs.mesh = hs::parseMeshFormat(mesh_format);
      gen.backend = hs::parseBackend(backend);
      hs::parseMapFormats(maps, gen.outputs);
      std::array<int, 2> wh = hs::parseImageSize(size);
      gen.view.width = wh[0];
      gen.view.height = wh[1];
      gen.outputs.exr_codec = hs::parseExrCodec(codec);
      gen.sensor = hs::loadSensor(sensor);
      gen.background = hs::loadBackground(background);
      gen.arm = hs::parseArm(arm);
      gen.object = hs::parseObjectKind(object);
      gen.outputs.sensor_depth = !gen.sensor.ideal();
      if (sensor_seed_opt->count() == 0) gen.sensor_seed = gen_sampler.opt.seed;
      if (shard_opt->count()) gen.shard = hs::parseShard(shard); // '' too: an error
      hs::setFsyncEveryFile(fsync_all);
      // Before any OpenCL or oneTBB work: the thread caps, OpenEXR's pool, the allocator.
      hs::ProcessSettings process(threads);
      for (const std::string& note : process.notices())
        std::fprintf(stderr, "handsynth: note: %s\n", note.c_str());
      hs::GenerateReport r = hs::runGenerate(gen, stderr);
      if (!gen.quiet) printSummary(r, gen.out_dir);
      if (!gen.quiet && gen.sample)
        std::fprintf(stderr,
                     "handsynth: sampled (%s, seed %llu): %zu draws rejected over %.2f mm "
                     "penetration, %zu unresolved; record %s/dataset.json\n",
                     gen_sample.c_str(), static_cast<unsigned long long>(gen.sample->seed),
                     r.rejected_draws, gen.sample->max_penetration_mm, r.unresolved,
                     gen.out_dir.c_str());
      return 0;
    }
  } catch (const hs::Interrupted& e) {
    std::fprintf(stderr, "handsynth: %s\n", e.what());
    return 128 + e.signal();
  } catch (const hs::OutOfRangeError& e) {
    // The library names values and files; the flag that changes the rule is the CLI's to say.
    std::fprintf(stderr, "handsynth: error: %s (use --clamp to clamp)\n", e.what());
    return 1;
  } catch (const hs::Error& e) {
    std::fprintf(stderr, "handsynth: error: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "handsynth: internal error: %s\n", e.what());
    return 2;
  }
  return 0;
}
