// The include graph of the sources runs one way (CMakeLists.txt, "host/ in stage folders"):
//   util, kernels (0) <- model (1) <- poses, eval, render (2) <- io, sensor (3) <- sinks (4) <-
//   job (5)
//   <- cli, bench, tests (6).
// A file may include files of strictly lower rank or of its own folder; folders of the same
// rank do not see each other (poses does not include render, kernels includes nothing from
// host). Also: no include cycles, and every quoted include names an existing file relative to
// the source root (the generated "kernel_sources.h" only from host/eval/cl_evaluator.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Include {
  std::string target; // as written between the quotes
  int line = 0;       // 1-based line of the #include
};

// Source-root-relative path (e.g. "host/eval/evaluator.h") -> its quoted includes.
using IncludeGraph = std::map<std::string, std::vector<Include>>;

const char* const kGeneratedHeader = "kernel_sources.h";
const char* const kGeneratedHeaderUser = "host/eval/cl_evaluator.cpp";

// The layer folder of a path: "host/<stage>" under host/, else the top folder ("kernels",
// "cli", "bench", "tests"). Files in subfolders of a layer (e.g. tests/golden/...) belong to it.
std::string layerFolder(const std::string& path) {
  const size_t slash = path.find('/');
  if (slash == std::string::npos) return "";
  const std::string top = path.substr(0, slash);
  if (top != "host") return top;
  const size_t next = path.find('/', slash + 1);
  if (next == std::string::npos) return "";
  return path.substr(0, next);
}

// Rank of a layer folder, -1 if it is not one of the known layers.
int layerRank(const std::string& folder) {
  static const std::map<std::string, int> ranks = {
      {"host/util", 0}, {"kernels", 0},     {"host/model", 1}, {"host/poses", 2},
      {"host/eval", 2}, {"host/render", 2}, {"host/io", 3},    {"host/sensor", 3}, {"host/sinks", 4},
      {"host/job", 5},  {"cli", 6},         {"bench", 6},      {"tests", 6},
  };
  auto it = ranks.find(folder);
  return it == ranks.end() ? -1 : it->second;
}

// Quoted includes of one file's text (lines inside /* */ comments are ignored).
std::vector<Include> parseIncludes(const std::string& text) {
  static const std::regex include_re(R"re(^\s*#\s*include\s*"([^"]*)")re");
  std::vector<Include> out;
  std::istringstream in(text);
  bool in_comment = false;
  int line_no = 0;
  for (std::string line; std::getline(in, line);) {
    ++line_no;
    // Strip block comments (enough for this code base: no "/*" inside string literals on
    // #include lines).
    std::string code;
    for (size_t i = 0; i < line.size();) {
      if (in_comment) {
        size_t end = line.find("*/", i);
        if (end == std::string::npos) {
          i = line.size();
        } else {
          in_comment = false;
          i = end + 2;
        }
      } else {
        size_t start = line.find("/*", i);
        size_t slashes = line.find("//", i);
        if (slashes != std::string::npos && (start == std::string::npos || slashes < start)) {
          code += line.substr(i, slashes - i);
          break;
        }
        if (start == std::string::npos) {
          code += line.substr(i);
          break;
        }
        code += line.substr(i, start - i);
        in_comment = true;
        i = start + 2;
      }
    }
    std::smatch m;
    if (std::regex_search(code, m, include_re)) out.push_back({m[1].str(), line_no});
  }
  return out;
}

// Every violation of the rules in `graph`, one line each ("file:line -> include: why"). A
// target resolves when it is a key of `graph` (the caller reads every file of the layers).
std::vector<std::string> checkLayers(const IncludeGraph& graph) {
  std::vector<std::string> problems;
  auto where = [](const std::string& file, const Include& inc) {
    return file + ":" + std::to_string(inc.line) + " -> \"" + inc.target + "\": ";
  };

  // (a) ranks and (c) resolution.
  for (const auto& [file, includes] : graph) {
    const std::string folder = layerFolder(file);
    const int rank = layerRank(folder);
    if (rank < 0) problems.push_back(file + ": not in a known layer folder ('" + folder + "')");
    for (const Include& inc : includes) {
      if (inc.target == kGeneratedHeader) {
        if (file != kGeneratedHeaderUser)
          problems.push_back(where(file, inc) + "the generated header may only be included by " +
                             kGeneratedHeaderUser);
        continue;
      }
      if (!graph.count(inc.target)) {
        problems.push_back(where(file, inc) +
                           "does not resolve to a file under host/, kernels/, cli/, bench/ or "
                           "tests/ (paths are relative to the source root)");
        continue;
      }
      const std::string to_folder = layerFolder(inc.target);
      const int to_rank = layerRank(to_folder);
      if (rank < 0 || to_rank < 0 || to_folder == folder) continue;
      if (to_rank == rank)
        problems.push_back(where(file, inc) + "same rank, other folder (" + folder + " and " +
                           to_folder + " are both rank " + std::to_string(rank) + ")");
      else if (to_rank > rank)
        problems.push_back(where(file, inc) + "upward include (" + folder + " is rank " +
                           std::to_string(rank) + ", " + to_folder + " is rank " +
                           std::to_string(to_rank) + ")");
    }
  }

  // (b) cycles, between modules: a header and its .cpp are one module (host/eval/evaluator.h
  // and .cpp are "host/eval/evaluator"), so evaluator.cpp including cl_evaluator.h while
  // cl_evaluator.h includes evaluator.h is a cycle, as a reader of the code sees it. A .cpp
  // including its own header is not an edge; a file including itself is. Depth-first search;
  // every back edge is one cycle, reported as the path around it.
  auto module = [](const std::string& file) {
    const size_t dot = file.rfind('.');
    return dot == std::string::npos ? file : file.substr(0, dot);
  };
  std::map<std::string, std::set<std::string>> edges;
  for (const auto& [file, includes] : graph) {
    edges[module(file)];
    for (const Include& inc : includes) {
      if (!graph.count(inc.target)) continue; // unresolved: reported above
      if (module(inc.target) == module(file) && inc.target != file) continue;
      edges[module(file)].insert(module(inc.target));
    }
  }
  enum Color { kWhite, kGrey, kBlack };
  std::map<std::string, Color> color;
  for (const auto& entry : edges) color[entry.first] = kWhite;
  std::vector<std::string> stack;
  std::function<void(const std::string&)> visit = [&](const std::string& node) {
    color[node] = kGrey;
    stack.push_back(node);
    for (const std::string& next : edges.at(node)) {
      if (color[next] == kGrey) {
        std::string cycle;
        auto from = std::find(stack.begin(), stack.end(), next);
        for (auto s = from; s != stack.end(); ++s) cycle += *s + " -> ";
        problems.push_back("include cycle: " + cycle + next);
      } else if (color[next] == kWhite) {
        visit(next);
      }
    }
    stack.pop_back();
    color[node] = kBlack;
  };
  for (const auto& entry : edges)
    if (color[entry.first] == kWhite) visit(entry.first);
  return problems;
}

std::string joinLines(const std::vector<std::string>& lines) {
  std::string out;
  for (const std::string& l : lines) out += "  " + l + "\n";
  return out;
}

// Every .h/.cpp/.cl file under the layer roots of the source tree, with its includes.
IncludeGraph readSourceTree(const std::string& root) {
  IncludeGraph graph;
  for (const char* top : {"host", "kernels", "cli", "bench", "tests"}) {
    const fs::path dir = fs::path(root) / top;
    if (!fs::is_directory(dir)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(dir)) {
      if (!entry.is_regular_file()) continue;
      const std::string ext = entry.path().extension().string();
      if (ext != ".h" && ext != ".cpp" && ext != ".cl") continue;
      std::ifstream in(entry.path(), std::ios::binary);
      std::ostringstream text;
      text << in.rdbuf();
      const std::string rel = fs::relative(entry.path(), root).generic_string();
      graph[rel] = parseIncludes(text.str());
    }
  }
  return graph;
}

// The kernel file list of CMakeLists.txt (the files of `set(HANDSYNTH_KERNEL_FILES ...)`, in
// order; comments skipped), empty if there is none.
std::vector<std::string> kernelFileList(const std::string& cmake_text) {
  std::string code; // the text without # comments
  std::istringstream in(cmake_text);
  for (std::string line; std::getline(in, line);) code += line.substr(0, line.find('#')) + "\n";
  static const std::regex set_re(R"re(set\(\s*HANDSYNTH_KERNEL_FILES\s+([^)]*)\))re");
  std::smatch m;
  std::vector<std::string> files;
  if (!std::regex_search(code, m, set_re)) return files;
  std::istringstream words(m[1].str());
  for (std::string w; words >> w;) files.push_back(w);
  return files;
}

// The kernel modules travel two ways: C++ includes kernels/hand_model.h, which includes the
// modules in order; the OpenCL program is the concatenation of the kernel file list (the one
// source of truth for the order), modules first, then the .cl files. Every violation of the
// rules that keep the two the same, one line each.
std::vector<std::string> checkKernelModules(const std::vector<std::string>& list,
                                            const IncludeGraph& graph) {
  const std::string umbrella = "kernels/hand_model.h";
  std::vector<std::string> problems, modules;
  auto isHeader = [](const std::string& f) {
    return f.size() > 2 && f.compare(f.size() - 2, 2, ".h") == 0;
  };
  bool saw_cl = false;
  for (const std::string& f : list) {
    if (f.rfind("kernels/", 0) != 0) problems.push_back(f + ": kernel file outside kernels/");
    if (f == umbrella) {
      problems.push_back(f + ": the umbrella is for C++ only, not in the kernel file list");
    } else if (isHeader(f)) {
      if (saw_cl) problems.push_back(f + ": module after a .cl file in the kernel file list");
      modules.push_back(f);
    } else {
      saw_cl = true;
    }
    if (!graph.count(f)) problems.push_back(f + ": listed kernel file does not exist");
  }
  if (!saw_cl) problems.push_back("kernel file list: no .cl file");
  if (!graph.count(umbrella)) {
    problems.push_back(umbrella + ": missing");
    return problems;
  }
  std::vector<std::string> included;
  for (const Include& inc : graph.at(umbrella)) included.push_back(inc.target);
  if (included != modules) {
    std::string want, got;
    for (const std::string& f : modules) want += " " + f;
    for (const std::string& f : included) got += " " + f;
    problems.push_back(umbrella + ": includes" + got +
                       ", but the kernel file list (the OpenCL order) is" + want);
  }
  for (const auto& [file, includes] : graph) {
    const bool is_module = std::find(modules.begin(), modules.end(), file) != modules.end();
    if (is_module)
      for (const Include& inc : includes)
        problems.push_back(file + ":" + std::to_string(inc.line) + " -> \"" + inc.target +
                           "\": a kernel module includes nothing (OpenCL concatenates them)");
    if (file.rfind("kernels/", 0) == 0 && isHeader(file) && file != umbrella && !is_module)
      problems.push_back(file + ": kernel header not in the kernel file list");
    if (file.rfind("kernels/", 0) != 0)
      for (const Include& inc : includes)
        if (std::find(modules.begin(), modules.end(), inc.target) != modules.end())
          problems.push_back(file + ":" + std::to_string(inc.line) + " -> \"" + inc.target +
                             "\": include " + umbrella + ", not a kernel module");
  }
  return problems;
}

bool contains(const std::vector<std::string>& problems, const std::string& a,
              const std::string& b = "") {
  return std::any_of(problems.begin(), problems.end(), [&](const std::string& p) {
    return p.find(a) != std::string::npos && p.find(b) != std::string::npos;
  });
}

TEST(Layers, IncludeGraphHasNoCycleAndRunsOneWay) {
  const IncludeGraph graph = readSourceTree(HANDSYNTH_SOURCE_DIR);
  // Not vacuous: the tree was read, with its includes.
  EXPECT_GT(graph.size(), 50u);
  size_t edges = 0;
  for (const auto& entry : graph) edges += entry.second.size();
  EXPECT_GT(edges, 100u);
  for (const char* known : {"host/util/error.h", "host/eval/evaluator.h", "kernels/hand_model.h",
                            "kernels/hand_model.cl", "cli/main.cpp", "tests/unit/test_layers.cpp"})
    EXPECT_TRUE(graph.count(known)) << known;
  ASSERT_TRUE(graph.count("host/eval/evaluator.h"));
  bool saw_kernel_include = false;
  for (const Include& inc : graph.at("host/eval/evaluator.h"))
    saw_kernel_include |= inc.target == "kernels/hand_model.h";
  EXPECT_TRUE(saw_kernel_include) << "parser missed #include \"kernels/hand_model.h\"";

  const std::vector<std::string> problems = checkLayers(graph);
  EXPECT_TRUE(problems.empty()) << problems.size() << " layering violation(s):\n"
                                << joinLines(problems);
}

TEST(Layers, KernelModulesReachCppAndOpenClInOneOrder) {
  const IncludeGraph graph = readSourceTree(HANDSYNTH_SOURCE_DIR);
  std::ifstream in(fs::path(HANDSYNTH_SOURCE_DIR) / "CMakeLists.txt", std::ios::binary);
  std::ostringstream cmake;
  cmake << in.rdbuf();
  const std::vector<std::string> list = kernelFileList(cmake.str());
  // Not vacuous: the list was found, with several modules and the .cl file last.
  ASSERT_GT(list.size(), 3u);
  EXPECT_EQ(list.front(), "kernels/hs_platform.h");
  EXPECT_EQ(list.back(), "kernels/hand_model.cl");
  const std::vector<std::string> problems = checkKernelModules(list, graph);
  EXPECT_TRUE(problems.empty()) << joinLines(problems);

  // The checker itself, on a small tree.
  const IncludeGraph clean = {
      {"kernels/hand_model.h", {{"kernels/a.h", 3}, {"kernels/b.h", 4}}},
      {"kernels/a.h", {}},
      {"kernels/b.h", {}},
      {"kernels/k.cl", {}},
      {"host/model/x.h", {{"kernels/hand_model.h", 1}}},
  };
  EXPECT_EQ(kernelFileList("# set(HANDSYNTH_KERNEL_FILES kernels/old.h)\n"
                           "set(HANDSYNTH_KERNEL_FILES\n  kernels/a.h # first\n  kernels/b.h\n"
                           "  kernels/k.cl)\n"),
            (std::vector<std::string>{"kernels/a.h", "kernels/b.h", "kernels/k.cl"}));
  const std::vector<std::string> good = {"kernels/a.h", "kernels/b.h", "kernels/k.cl"};
  EXPECT_TRUE(checkKernelModules(good, clean).empty())
      << joinLines(checkKernelModules(good, clean));
  IncludeGraph bad = clean;
  bad["kernels/hand_model.h"] = {{"kernels/b.h", 3}, {"kernels/a.h", 4}}; // order swapped
  bad["kernels/b.h"] = {{"kernels/a.h", 2}};                              // module includes
  bad["kernels/c.h"] = {};                                                // not listed
  bad["host/model/y.h"] = {{"kernels/a.h", 5}};                           // module directly
  const std::vector<std::string> found = checkKernelModules(good, bad);
  const std::string all = joinLines(found);
  EXPECT_TRUE(contains(found, "kernels/hand_model.h: includes kernels/b.h kernels/a.h",
                       "is kernels/a.h kernels/b.h"))
      << all;
  EXPECT_TRUE(contains(found, "kernels/b.h:2 -> \"kernels/a.h\"", "includes nothing")) << all;
  EXPECT_TRUE(contains(found, "kernels/c.h", "not in the kernel file list")) << all;
  EXPECT_TRUE(contains(found, "host/model/y.h:5 -> \"kernels/a.h\"", "not a kernel module")) << all;
  EXPECT_EQ(found.size(), 4u) << all;
  const std::vector<std::string> misordered = {"kernels/a.h", "kernels/k.cl", "kernels/b.h"};
  EXPECT_TRUE(contains(checkKernelModules(misordered, clean), "kernels/b.h", "after a .cl"));
}

TEST(Layers, CheckerReportsCyclesUpwardAndSideIncludes) {
  // The parser: quoted includes only, comments skipped, line numbers kept.
  const std::vector<Include> parsed = parseIncludes("// #include \"host/a.h\"\n"
                                                    "#include <vector>\n"
                                                    "  #  include \"host/util/error.h\"\n"
                                                    "/* #include \"host/b.h\"\n"
                                                    "   #include \"host/c.h\" */\n"
                                                    "#include \"host/model/dofs.h\" // why\n");
  ASSERT_EQ(parsed.size(), 2u);
  EXPECT_EQ(parsed[0].target, "host/util/error.h");
  EXPECT_EQ(parsed[0].line, 3);
  EXPECT_EQ(parsed[1].target, "host/model/dofs.h");
  EXPECT_EQ(parsed[1].line, 6);

  // A clean graph passes.
  IncludeGraph clean = {
      {"host/util/error.h", {}},
      {"kernels/hand_model.h", {}},
      {"host/model/dofs.h", {{"kernels/hand_model.h", 1}, {"host/util/error.h", 2}}},
      {"host/eval/cl_evaluator.cpp", {{"host/model/dofs.h", 1}, {"kernel_sources.h", 2}}},
      {"tests/test_x.cpp", {{"host/eval/cl_evaluator.cpp", 1}, {"tests/test_support.h", 2}}},
      {"tests/test_support.h", {{"host/util/error.h", 1}}},
  };
  EXPECT_TRUE(checkLayers(clean).empty()) << joinLines(checkLayers(clean));

  IncludeGraph bad = clean;
  bad["host/util/a.h"] = {{"host/util/b.h", 4}};            // cycle a -> b -> a
  bad["host/util/b.h"] = {{"host/util/a.h", 7}};            //
  bad["host/model/up.h"] = {{"host/job/pipeline.h", 3}};    // upward
  bad["host/job/pipeline.h"] = {};                          //
  bad["host/poses/side.h"] = {{"host/render/camera.h", 2}}; // same rank, other folder
  bad["host/render/camera.h"] = {};                         //
  bad["kernels/k.h"] = {{"host/util/error.h", 1}};          // kernels into host
  bad["host/io/missing.cpp"] = {{"host/io/nowhere.h", 9}};  // unresolved
  bad["host/eval/other.cpp"] = {{"kernel_sources.h", 5}};   // generated, wrong user
  bad["host/eval/self.h"] = {{"host/eval/self.h", 1}};      // self cycle
  bad["host/eval/fac.cpp"] = {{"host/eval/fac.h", 1}, {"host/eval/cl.h", 2}}; // module cycle:
  bad["host/eval/fac.h"] = {};                                                // fac.cpp -> cl.h,
  bad["host/eval/cl.h"] = {{"host/eval/fac.h", 3}};                           // cl.h -> fac.h
  bad["stray/file.cpp"] = {};                                                 // no layer
  const std::vector<std::string> problems = checkLayers(bad);
  const std::string all = joinLines(problems);
  EXPECT_TRUE(contains(problems, "include cycle: host/util/a -> host/util/b -> host/util/a"))
      << all;
  EXPECT_TRUE(contains(problems, "include cycle: host/eval/self -> host/eval/self")) << all;
  EXPECT_TRUE(contains(problems, "include cycle: host/eval/cl -> host/eval/fac -> host/eval/cl"))
      << all;
  EXPECT_TRUE(contains(problems, "host/model/up.h:3 -> \"host/job/pipeline.h\"", "upward")) << all;
  EXPECT_TRUE(contains(problems, "host/poses/side.h:2 -> \"host/render/camera.h\"", "same rank"))
      << all;
  EXPECT_TRUE(contains(problems, "kernels/k.h:1 -> \"host/util/error.h\"", "same rank")) << all;
  EXPECT_TRUE(contains(problems, "host/io/missing.cpp:9 -> \"host/io/nowhere.h\"", "resolve"))
      << all;
  EXPECT_TRUE(contains(problems, "host/eval/other.cpp:5 -> \"kernel_sources.h\"")) << all;
  EXPECT_TRUE(contains(problems, "stray/file.cpp", "not in a known layer")) << all;
  EXPECT_EQ(problems.size(), 9u) << all; // and nothing from the clean part
}

} // namespace
