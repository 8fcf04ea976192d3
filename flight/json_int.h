// Reading a JSON number of a flight or camera file into an int without undefined behaviour.
// nlohmann's get<int>() converts with static_cast, which is undefined for a number past int's
// range (a damaged "height": 7.6e126 was found by fuzz_flight_folder).
#pragma once

#include <climits>
#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

namespace navmark::flight {

// obj[key] as an int. A whole number within int's range is read (1024 and 1024.0 alike);
// anything else (7.5, 7.6e126, -1e300, a string) throws a nlohmann::json exception, which the
// readers report as damage like any other.
inline int IntAt(const nlohmann::json& obj, const char* key) {
  const nlohmann::json& v = obj.at(key);
  if (v.is_number_unsigned()) {
    if (v.get<uint64_t>() <= uint64_t{INT_MAX}) return static_cast<int>(v.get<uint64_t>());
  } else if (v.is_number_integer()) {
    const int64_t x = v.get<int64_t>();
    if (x >= INT_MIN && x <= INT_MAX) return static_cast<int>(x);
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    if (d == std::floor(d) && d >= INT_MIN && d <= INT_MAX) return static_cast<int>(d);
  }
  throw nlohmann::json::out_of_range::create(
      406, std::string("\"") + key + "\" must be a whole number within +-2147483647", &v);
}

}  // namespace navmark::flight
