#include "client/recorder/flight_journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

namespace navmark::client::recorder {
namespace {

constexpr char kFileMagic[4] = {'N', 'M', 'J', '1'};
constexpr uint32_t kRecordMagic = 0x4352'4D4E;  // "NMRC" little-endian
constexpr uint32_t kMaxPayload = 64u << 20;

void PutU32(std::string& s, uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }
void PutU64(std::string& s, uint64_t v) { s.append(reinterpret_cast<const char*>(&v), 8); }
void PutVarint(std::string& s, uint64_t v) {
  while (v >= 0x80) {
    s.push_back(char(v | 0x80));
    v >>= 7;
  }
  s.push_back(char(v));
}
void PutIds(std::string& s, std::vector<int64_t> ids) {
  std::sort(ids.begin(), ids.end());
  PutVarint(s, ids.size());
  int64_t prev = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    // The first is zig-zag encoded (ids could be negative in principle), the rest are deltas.
    const uint64_t v =
        i == 0 ? (uint64_t(ids[0]) << 1) ^ uint64_t(ids[0] >> 63) : uint64_t(ids[i] - prev);
    PutVarint(s, v);
    prev = ids[i];
  }
}

struct Cursor {
  const char* p;
  const char* end;
  bool ok = true;
  uint64_t Varint() {
    uint64_t v = 0;
    for (int shift = 0; shift < 64; shift += 7) {
      if (p >= end) break;
      const uint8_t b = uint8_t(*p++);
      v |= uint64_t(b & 0x7F) << shift;
      if (!(b & 0x80)) return v;
    }
    ok = false;
    return 0;
  }
  template <typename T>
  T Fixed() {
    T v{};
    if (end - p < int(sizeof(T))) {
      ok = false;
      return v;
    }
    std::memcpy(&v, p, sizeof(T));
    p += sizeof(T);
    return v;
  }
  std::vector<int64_t> Ids() {
    const uint64_t n = Varint();
    std::vector<int64_t> ids;
    if (!ok || n > uint64_t(end - p)) {
      ok = false;
      return ids;
    }
    ids.reserve(n);
    int64_t prev = 0;
    for (uint64_t i = 0; i < n && ok; ++i) {
      const uint64_t v = Varint();
      if (i == 0) {
        prev = int64_t(v >> 1) ^ -int64_t(v & 1);
      } else if (v > uint64_t(INT64_MAX) || __builtin_add_overflow(prev, int64_t(v), &prev)) {
        ok = false;  // a delta no sorted list of int64 ids has (found by fuzz_flight_journal)
        break;
      }
      ids.push_back(prev);
    }
    return ids;
  }
};

std::string Encode(const FrameObservations& o) {
  std::string s;
  PutU64(s, uint64_t(o.frame));
  uint64_t t;
  std::memcpy(&t, &o.time_s, 8);
  PutU64(s, t);
  PutIds(s, o.queried);
  PutIds(s, o.inliers);
  PutIds(s, o.outliers);
  return s;
}

bool Decode(const char* p, size_t n, FrameObservations* o) {
  Cursor c{p, p + n};
  o->frame = int64_t(c.Fixed<uint64_t>());
  o->time_s = c.Fixed<double>();
  o->queried = c.Ids();
  o->inliers = c.Ids();
  o->outliers = c.Ids();
  return c.ok && c.p == c.end;
}

uint64_t Checksum(uint64_t seq, const char* payload, size_t n) {
  XXH3_state_t* st = XXH3_createState();
  XXH3_64bits_reset(st);
  XXH3_64bits_update(st, &seq, 8);
  XXH3_64bits_update(st, payload, n);
  const uint64_t h = XXH3_64bits_digest(st);
  XXH3_freeState(st);
  return h;
}

common::Status WriteAll(int fd, const std::string& s, const std::string& path) {
  size_t done = 0;
  while (done < s.size()) {
    const ssize_t w = ::write(fd, s.data() + done, s.size() - done);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) {
      return common::Internal("cannot write the flight journal '" + path +
                              "': " + std::strerror(errno));
    }
    done += size_t(w);
  }
  return common::OkStatus();
}

}  // namespace

common::StatusOr<JournalContents> ReadJournal(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return common::NotFound("flight journal '" + path + "' cannot be read");
  const std::string data((std::istreambuf_iterator<char>(in)), {});
  JournalContents j;
  if (data.size() < 6 || std::memcmp(data.data(), kFileMagic, 4) != 0) {
    return common::DataLoss("'" + path + "' is not a NavMark flight journal");
  }
  uint16_t id_len;
  std::memcpy(&id_len, data.data() + 4, 2);
  if (data.size() < 6u + id_len) return common::DataLoss("'" + path + "' has a torn header");
  j.flight_id = data.substr(6, id_len);
  size_t pos = 6 + id_len;
  for (uint64_t seq = 0;; ++seq) {
    j.valid_bytes = int64_t(pos);
    if (pos == data.size()) break;
    const size_t left = data.size() - pos;
    if (left < 16) {
      j.damage = "record " + std::to_string(seq) + " is cut short (power lost while writing?)";
      break;
    }
    uint32_t magic, len;
    uint64_t s;
    std::memcpy(&magic, data.data() + pos, 4);
    std::memcpy(&len, data.data() + pos + 4, 4);
    std::memcpy(&s, data.data() + pos + 8, 8);
    if (magic != kRecordMagic || len > kMaxPayload || s != seq) {
      j.damage = "record " + std::to_string(seq) + " has a damaged frame header";
      break;
    }
    if (left < 16 + size_t(len) + 8) {
      j.damage = "record " + std::to_string(seq) + " is cut short (power lost while writing?)";
      break;
    }
    const char* payload = data.data() + pos + 16;
    uint64_t sum;
    std::memcpy(&sum, payload + len, 8);
    FrameObservations o;
    if (sum != Checksum(seq, payload, len)) {
      j.damage = "record " + std::to_string(seq) + " fails its checksum";
      break;
    }
    if (!Decode(payload, len, &o)) {
      j.damage = "record " + std::to_string(seq) + " passes its checksum but cannot be decoded";
      break;
    }
    j.records.push_back(std::move(o));
    pos += 16 + len + 8;
  }
  j.torn_bytes = int64_t(data.size()) - j.valid_bytes;
  return j;
}

common::StatusOr<FlightJournal> FlightJournal::Open(const std::string& path,
                                                    const std::string& flight_id) {
  if (flight_id.size() > 4096) return common::InvalidArgument("flight id is too long");
  FlightJournal f;
  f.path_ = path;
  struct stat st;
  if (::stat(path.c_str(), &st) == 0 && st.st_size > 0) {
    NAVMARK_ASSIGN_OR_RETURN(auto j, ReadJournal(path));
    if (j.flight_id != flight_id) {
      return common::FailedPrecondition("'" + path + "' is the journal of flight '" + j.flight_id +
                                        "', not '" + flight_id + "'");
    }
    f.fd_ = ::open(path.c_str(), O_WRONLY | O_CLOEXEC);
    if (f.fd_ < 0) return common::Internal("cannot open '" + path + "': " + std::strerror(errno));
    // Cut off a torn tail so new records follow the intact ones.
    if (j.torn_bytes > 0 && ::ftruncate(f.fd_, j.valid_bytes) != 0) {
      return common::Internal("cannot truncate the torn tail of '" + path +
                              "': " + std::strerror(errno));
    }
    if (::lseek(f.fd_, j.valid_bytes, SEEK_SET) < 0) {
      return common::Internal("cannot seek in '" + path + "': " + std::strerror(errno));
    }
    f.offset_ = j.valid_bytes;
    f.next_seq_ = int64_t(j.records.size());
    f.recovered_ = f.next_seq_;
    f.dropped_bytes_ = j.torn_bytes;
    return f;
  }
  f.fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (f.fd_ < 0) return common::Internal("cannot create '" + path + "': " + std::strerror(errno));
  std::string header(kFileMagic, 4);
  const uint16_t n = uint16_t(flight_id.size());
  header.append(reinterpret_cast<const char*>(&n), 2);
  header += flight_id;
  NAVMARK_RETURN_IF_ERROR(WriteAll(f.fd_, header, path));
  if (::fsync(f.fd_) != 0) return common::Internal("cannot sync '" + path + "'");
  f.offset_ = int64_t(header.size());
  return f;
}

FlightJournal::FlightJournal(FlightJournal&& o) noexcept { *this = std::move(o); }
FlightJournal& FlightJournal::operator=(FlightJournal&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
    offset_ = o.offset_;
    path_ = std::move(o.path_);
    next_seq_ = o.next_seq_;
    recovered_ = o.recovered_;
    dropped_bytes_ = o.dropped_bytes_;
  }
  return *this;
}
FlightJournal::~FlightJournal() {
  if (fd_ >= 0) ::close(fd_);
}

common::Status FlightJournal::Append(const FrameObservations& obs) {
  if (fd_ < 0) return common::FailedPrecondition("the flight journal is not open");
  const std::string payload = Encode(obs);
  if (payload.size() > kMaxPayload) return common::InvalidArgument("frame record too large");
  std::string rec;
  rec.reserve(payload.size() + 24);
  PutU32(rec, kRecordMagic);
  PutU32(rec, uint32_t(payload.size()));
  PutU64(rec, uint64_t(next_seq_));
  rec += payload;
  PutU64(rec, Checksum(uint64_t(next_seq_), payload.data(), payload.size()));
  if (auto st = WriteAll(fd_, rec, path_); !st.ok()) {
    // Leave no partial record behind for the next Append to follow.
    if (::ftruncate(fd_, offset_) == 0) ::lseek(fd_, offset_, SEEK_SET);
    return st;
  }
  // Durable before we say so: a record the caller was told is written survives power loss.
  if (::fdatasync(fd_) != 0) {
    return common::Internal("cannot sync the flight journal '" + path_ +
                            "': " + std::strerror(errno));
  }
  ++next_seq_;
  offset_ += int64_t(rec.size());
  return common::OkStatus();
}

}  // namespace navmark::client::recorder
