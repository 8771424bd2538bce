// libFuzzer: `dangerfield eval`'s JSON, parsed strictly and evaluated. Whatever
// the bytes, the answer is finite or the input is refused with ConfigError.
#include <cmath>
#include <cstdlib>
#include <string>

#include "dangerfield/io/field_json.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const nlohmann::json doc = dangerfield::io::parse_json_strict(
        std::string(reinterpret_cast<const char*>(data), size), "fuzz");
    const auto answer = dangerfield::io::evaluate_field_query(doc, "fuzz");
    const nlohmann::json out = dangerfield::io::field_result_json(
        answer->model, answer->data, answer->result, &answer->query.cloud, &answer->cloud_stats);
    if (!std::isfinite(out["df"].get<double>())) std::abort();
  } catch (const dangerfield::io::ConfigError&) {
    // Rejected with the key and what was expected: fine.
  }
  return 0;
}
