// What the fuzz targets share: a scratch folder of their own, seeds written by the real
// writers, and a check that aborts (so libFuzzer keeps the input) when a property fails.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace navmark::fuzz {

// A folder for this process's scratch files, made on first use and removed at exit.
const std::string& ScratchDir();
// Writes `bytes` to `path` (truncating), or aborts: a fuzz target cannot go on without it.
void WriteFileOrDie(const std::string& path, std::string_view bytes);
std::string ReadFileOrDie(const std::string& path);

// With NAVMARK_FUZZ_SEEDS=DIR in the environment, writes each seed as DIR/seed-N (the seeds
// come from the real writers, so they follow the formats as they are). scripts/fuzz.sh sets it
// on a target's first run to fill its corpus.
void WriteSeedsIfAsked(const std::vector<std::string>& seeds);

// A property every input must keep; aborts with `what` (libFuzzer then saves the input).
void Check(bool ok, const char* what);

}  // namespace navmark::fuzz
