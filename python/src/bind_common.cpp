// handsynth._handsynth: the shared helpers of bind_common.h and handsynth.Error.
#include "python/src/bind_common.h"

#include "host/util/error.h"

#include <cctype>
#include <map>
#include <utility>

namespace hs::python {

std::string pythonWording(const std::string& message) {
  static const std::map<std::string, std::string> kKeyword = {
      {"rotation", "rotation_deg"},   {"translation", "translation_mm"},
      {"dip-ratio", "dip_pip_ratio"}, {"dip-noise", "dip_noise_deg"},
      {"noise", "noise_deg"},         {"max-penetration", "max_penetration_mm"},
      {"attempts", "max_attempts"},   {"camera", "cameras"},
      {"size", "height= and width"},  {"allow-duplicate-ids", "allow_duplicate_ids"}};
  std::string out;
  for (size_t i = 0; i < message.size();) {
    const bool flag = message.compare(i, 2, "--") == 0 && i + 2 < message.size() &&
                      std::islower(static_cast<unsigned char>(message[i + 2])) &&
                      (i == 0 || !std::isalnum(static_cast<unsigned char>(message[i - 1])));
    if (!flag) {
      out += message[i++];
      continue;
    }
    size_t end = i + 2;
    while (end < message.size() &&
           (std::islower(static_cast<unsigned char>(message[end])) ||
            std::isdigit(static_cast<unsigned char>(message[end])) || message[end] == '-'))
      ++end;
    std::string name = message.substr(i + 2, end - i - 2);
    while (!name.empty() && name.back() == '-') name.pop_back(), --end;
    auto it = kKeyword.find(name);
    std::string keyword = it != kKeyword.end() ? it->second : name;
    for (char& c : keyword)
      if (c == '-') c = '_';
    out += keyword + "=";
    i = end;
  }
  return out;
}

void warn(PyObject* category, const std::string& message) {
  if (PyErr_WarnEx(category, message.c_str(), 1) != 0) throw py::error_already_set();
}

HandSide parseHand(const std::string& hand) {
  return parseHandSide(hand);
}

const char* handName(HandSide hand) {
  return handSideName(hand);
}

std::string docstring(const std::string& summary, std::initializer_list<ArgDoc> args,
                      const std::string& returns) {
  std::string out = summary;
  if (args.size() > 0) {
    out += "\n\nArgs:";
    for (const ArgDoc& a : args) out += "\n    " + a.name + ": " + a.doc;
  }
  if (!returns.empty()) out += "\n\nReturns:\n    " + returns;
  return out;
}

namespace {

// handsynth.Error, set by registerErrors (a translator is a plain function: no captures).
PyObject* g_error_type = nullptr;

} // namespace

void registerErrors(py::module_& m) {
  // The exception type and pybind11's translator of hs::Error; that translator would pass the
  // library's message unchanged (CLI flags and all), so the one below, registered later and
  // therefore tried first, sets the same type with the message in Python's words.
  auto& error = py::register_exception<Error>(m, "Error", PyExc_ValueError);
  error.attr("__doc__") =
      "Bad input to handsynth (a malformed file, an out-of-range value, an unknown name) or a "
      "failed read: the message names the argument, file, row or column. A ValueError.";
  g_error_type = error.ptr();
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString(g_error_type, pythonWording(e.what()).c_str());
    }
  });
  m.def("python_wording", &pythonWording, py::arg("message"),
        docstring("A library message in Python's words: each command-line flag (--views) "
                  "becomes the keyword argument that carries it (views=). What handsynth.Error "
                  "messages go through.",
                  {{"message", "the library's message (str)"}}, "the reworded message (str)")
            .c_str());
}

} // namespace hs::python
