#include "common/log.h"

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <mutex>
#include <nlohmann/json.hpp>

namespace navmark::common::log {
namespace {
std::atomic<Level> g_level{Level::kWarning};
std::mutex g_mutex;

const char* LevelName(Level l) {
  switch (l) {
    case Level::kDebug:
      return "debug";
    case Level::kInfo:
      return "info";
    case Level::kWarning:
      return "warn";
    case Level::kError:
      return "error";
  }
  return "info";
}

// Values with spaces or quotes are JSON-quoted so that every line parses as key=value pairs.
std::string Quote(const std::string& v) {
  if (!v.empty() && v.find_first_of(" \t\n\"=") == std::string::npos) return v;
  return nlohmann::json(v).dump();
}
}  // namespace

void SetLevel(Level level) { g_level = level; }
Level GetLevel() { return g_level; }

void Write(Level level, std::string_view event, std::initializer_list<Field> fields) {
  if (level < g_level.load()) return;
  auto now = std::chrono::system_clock::now();
  std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char ts[32];
  std::strftime(ts, sizeof ts, "%Y-%m-%dT%H:%M:%SZ", &tm);
  std::string line =
      std::string("ts=") + ts + " level=" + LevelName(level) + " event=" + std::string(event);
  for (const auto& [k, v] : fields) line += " " + std::string(k) + "=" + Quote(v);
  std::lock_guard<std::mutex> lock(g_mutex);
  std::fprintf(stderr, "%s\n", line.c_str());
}

}  // namespace navmark::common::log
