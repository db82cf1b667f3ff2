#include "host/util/json_read.h"

#include "host/util/error.h"

#include <set>
#include <vector>

namespace hs {

nlohmann::json parseJsonStrict(const std::string& text, const std::string& origin) {
  using nlohmann::json;
  // The keys seen in each open object, innermost last (a duplicate is an error, not "the
  // last one wins").
  std::vector<std::set<std::string>> keys;
  std::string path;
  const json::parser_callback_t check = [&](int, json::parse_event_t event, json& parsed) {
    if (event == json::parse_event_t::object_start) keys.emplace_back();
    if (event == json::parse_event_t::object_end && !keys.empty()) keys.pop_back();
    if (event == json::parse_event_t::key && !keys.empty() &&
        !keys.back().insert(parsed.get<std::string>()).second)
      throw Error(origin + ": key \"" + parsed.get<std::string>() + "\" given twice in one object");
    return true;
  };
  try {
    return json::parse(text, check);
  } catch (const json::exception& e) {
    // parse_error (syntax), out_of_range 406 (a number too large for a double), ...
    throw Error(origin + ": not valid JSON: " + e.what());
  }
}

} // namespace hs
