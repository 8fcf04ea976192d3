// The flight journal reader (client/recorder/flight_journal.h) on any file: the first byte
// picks raw (the rest is the file) or framed (the rest is a flight id and record payloads,
// framed here with valid magic, sequence and XXH3 checksum, so the payload decoder behind the
// checksum is reached too). Whatever the bytes, the reader splits the file into an intact
// prefix and a torn tail that add up to the whole, and never reads past either.
#include <xxhash.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "client/recorder/flight_journal.h"
#include "fuzz/fuzz_support.h"

namespace {
using namespace navmark;

constexpr uint32_t kRecordMagic = 0x4352'4D4E;  // "NMRC", as the journal's header documents

template <typename T>
void Put(std::string& s, T v) {
  s.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// A journal file: header, then each payload framed as FlightJournal::Append frames it.
std::string Frame(std::string_view id, const std::vector<std::string_view>& payloads) {
  std::string f = "NMJ1";
  Put(f, static_cast<uint16_t>(id.size()));
  f += id;
  for (uint64_t seq = 0; seq < payloads.size(); ++seq) {
    const auto& p = payloads[seq];
    Put(f, kRecordMagic);
    Put(f, static_cast<uint32_t>(p.size()));
    Put(f, seq);
    f += p;
    XXH3_state_t* st = XXH3_createState();
    XXH3_64bits_reset(st);
    XXH3_64bits_update(st, &seq, 8);
    XXH3_64bits_update(st, p.data(), p.size());
    Put(f, XXH3_64bits_digest(st));
    XXH3_freeState(st);
  }
  return f;
}

const std::string& Path() {
  static const std::string p = fuzz::ScratchDir() + "/flight.journal";
  return p;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // Seeds from the real writer: a journal of three frames, raw and as framed payloads.
  const std::string seed_path = fuzz::ScratchDir() + "/seed.journal";
  auto j = client::recorder::FlightJournal::Open(seed_path, "seed-flight");
  fuzz::Check(j.ok(), "cannot write a seed journal");
  for (int f = 0; f < 3; ++f) {
    client::recorder::FrameObservations o;
    o.frame = f, o.time_s = 0.5 * f;
    o.queried = {10, 12, 400 + f, 90000};
    o.inliers = {12};
    o.outliers = {400 + f};
    fuzz::Check(j->Append(o).ok(), "cannot append to the seed journal");
  }
  const std::string file = fuzz::ReadFileOrDie(seed_path);
  std::string framed(1, '\1');
  framed += char(11);
  framed += "seed-flight";
  size_t pos = 6 + 11;
  while (pos + 16 <= file.size()) {
    uint32_t len;
    std::memcpy(&len, file.data() + pos + 4, 4);
    Put(framed, static_cast<uint16_t>(len));
    framed.append(file, pos + 16, len);
    pos += 16 + len + 8;
  }
  fuzz::WriteSeedsIfAsked({std::string(1, '\0') + file, framed});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string_view in(reinterpret_cast<const char*>(data + 1), size - 1);
  std::string file;
  std::string_view id;
  size_t payloads = 0;
  if (data[0] & 1) {
    if (in.empty()) return 0;
    const size_t id_len = std::min<size_t>(uint8_t(in[0]), in.size() - 1);
    id = in.substr(1, id_len);
    std::vector<std::string_view> parts;
    for (size_t at = 1 + id_len; at + 2 <= in.size();) {
      uint16_t len;
      std::memcpy(&len, in.data() + at, 2);
      at += 2;
      parts.push_back(in.substr(at, len));
      at += std::min<size_t>(len, in.size() - at);
    }
    payloads = parts.size();
    file = Frame(id, parts);
  } else {
    file = std::string(in);
  }
  fuzz::WriteFileOrDie(Path(), file);
  auto j = client::recorder::ReadJournal(Path());
  if (!j.ok()) return 0;
  fuzz::Check(j->valid_bytes >= 0 && j->torn_bytes >= 0 &&
                  j->valid_bytes + j->torn_bytes == int64_t(file.size()),
              "intact prefix and torn tail do not add up to the file");
  fuzz::Check(j->torn_bytes == 0 || !j->damage.empty(), "a torn tail without a reason");
  for (const auto& r : j->records) {
    fuzz::Check(std::is_sorted(r.queried.begin(), r.queried.end()), "queried ids out of order");
    fuzz::Check(std::is_sorted(r.inliers.begin(), r.inliers.end()), "inlier ids out of order");
    fuzz::Check(std::is_sorted(r.outliers.begin(), r.outliers.end()), "outlier ids out of order");
  }
  if (data[0] & 1) {
    fuzz::Check(j->flight_id == id, "the flight id read back differs");
    fuzz::Check(j->records.size() <= payloads, "more records than were framed");
  }
  return 0;
}
