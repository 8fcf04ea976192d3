#include "client/cache/tile_cache.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <xxhash.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstddef>
#include <cstring>
#include <random>

namespace navmark::client::cache {
namespace fs = std::filesystem;
using common::Status;
using common::StatusOr;

namespace {

// Entry layout: magic with the format version, payload size, fetched time, the tile and query
// key the entry is for (which must match its file's name), a checksum over all of those and the
// payload, then the serialized GetTileResponse. Little-endian (a per-aircraft cache). Version 1
// checked the payload only: its entries read as stale and are fetched again.
constexpr char kMagic[8] = {'N', 'M', 'T', 'I', 'L', 'E', '\0', '\2'};
struct Header {
  char magic[8];
  uint64_t payload_bytes;
  int64_t fetched_unix;
  int32_t z;
  uint32_t x;
  uint32_t y;
  uint32_t reserved;
  uint64_t query_key;
  uint64_t checksum;  // XXH3-64 of the payload, seeded with that of every byte before this
};
static_assert(sizeof(Header) == 56, "the entry header has no padding");

// The payload's hash seeded with the header's: one pass, no streaming state to allocate.
uint64_t EntryChecksum(const Header& h, const char* payload, size_t n) {
  return XXH3_64bits_withSeed(payload, n, XXH3_64bits(&h, offsetof(Header, checksum)));
}

// The tile and query key a cache file is named for: DIR/z/x/y-KEY.tile.
bool ParseEntryPath(const fs::path& p, common::TileId* tile, uint64_t* key) {
  const std::string stem = p.stem().string();
  const auto dash = stem.find('-');
  if (dash == std::string::npos || stem.size() - dash - 1 != 16) return false;
  char* end = nullptr;
  const std::string y = stem.substr(0, dash), k = stem.substr(dash + 1);
  const std::string x = p.parent_path().filename().string();
  const std::string z = p.parent_path().parent_path().filename().string();
  for (const std::string* part : {&y, &x, &z}) {
    if (part->empty() || part->size() > 10 ||
        part->find_first_not_of("0123456789") != std::string::npos) {
      return false;
    }
  }
  // At most 10 digits each: std::stoull cannot overflow, and the ranges are checked.
  const unsigned long long zn = std::stoull(z), xn = std::stoull(x), yn = std::stoull(y);
  if (zn > static_cast<unsigned long long>(common::kMaxTileZoom) || xn >> zn != 0 ||
      yn >> zn != 0) {
    return false;
  }
  tile->z = static_cast<int>(zn);
  tile->x = static_cast<uint32_t>(xn);
  tile->y = static_cast<uint32_t>(yn);
  *key = std::strtoull(k.c_str(), &end, 16);
  return end == k.c_str() + k.size();
}

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

Status Errno(const std::string& what) {
  // A full disk is the aircraft's to fix, not a bug: say so, and how.
  if (errno == ENOSPC || errno == EDQUOT || errno == EFBIG) {
    return Status(common::StatusCode::kResourceExhausted,
                  what + ": " + std::strerror(errno) +
                      "; the cache's disk is full. Entries already cached are intact; free space "
                      "on that disk or set --budget-mb below its free space");
  }
  return common::Internal(what + ": " + std::strerror(errno));
}

Status WriteAll(int fd, const char* p, size_t n, const std::string& path) {
  while (n > 0) {
    ssize_t w = ::write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return Errno("cannot write " + path);
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
  return common::OkStatus();
}

}  // namespace

std::string TileCache::QueryKey(const v1::TileQuery& q) {
  const std::string s = q.SerializeAsString();
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx",
                static_cast<unsigned long long>(XXH3_64bits(s.data(), s.size())));
  return buf;
}

fs::path TileCache::PathFor(const common::TileId& t, const std::string& key) const {
  return dir_ / std::to_string(t.z) / std::to_string(t.x) /
         (std::to_string(t.y) + "-" + key + ".tile");
}

StatusOr<std::unique_ptr<TileCache>> TileCache::Open(const fs::path& dir, int64_t budget) {
  if (budget <= 0) return common::InvalidArgument("the cache budget must be positive");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    return common::Internal("cannot create the cache folder " + dir.string() + ": " + ec.message());
  std::unique_ptr<TileCache> c(new TileCache(dir, budget));
  c->Scan();
  std::lock_guard<std::mutex> lock(c->mu_);
  c->Evict();
  return c;
}

void TileCache::Scan() {
  std::lock_guard<std::mutex> lock(mu_);
  entries_.clear();
  total_ = 0;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir_, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file()) continue;
    const std::string name = it->path().filename().string();
    if (name.find(".tmp.") != std::string::npos) {
      // Left by a write that never reached its rename (power loss): never valid.
      fs::remove(it->path(), ec);
      continue;
    }
    if (it->path().extension() != ".tile") continue;
    struct stat st {};
    if (stat(it->path().c_str(), &st) != 0) continue;
    const int64_t used = static_cast<int64_t>(st.st_atim.tv_sec) * 1000000000 + st.st_atim.tv_nsec;
    entries_[it->path().string()] = {static_cast<int64_t>(st.st_size), used};
    total_ += st.st_size;
  }
}

void TileCache::Evict() {
  while (total_ > budget_ && !entries_.empty()) {
    auto oldest = std::min_element(
        entries_.begin(), entries_.end(),
        [](const auto& a, const auto& b) { return a.second.last_use_ns < b.second.last_use_ns; });
    std::error_code ec;
    fs::remove(oldest->first, ec);
    total_ -= oldest->second.bytes;
    entries_.erase(oldest);
  }
}

int64_t TileCache::bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return total_;
}

StatusOr<CachedTile> TileCache::ReadEntry(const fs::path& p, bool touch) {
  const int fd = ::open(p.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return common::NotFound("not cached");
  struct stat st {};
  fstat(fd, &st);
  std::string data(static_cast<size_t>(st.st_size), '\0');
  size_t got = 0;
  while (got < data.size()) {
    ssize_t r = ::read(fd, data.data() + got, data.size() - got);
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) break;
    got += static_cast<size_t>(r);
  }
  ::close(fd);
  auto corrupt = [&](const std::string& why) -> Status {
    std::error_code ec;
    fs::remove(p, ec);
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = entries_.find(p.string()); it != entries_.end()) {
      total_ -= it->second.bytes;
      entries_.erase(it);
    }
    return common::DataLoss("cache entry " + p.string() + " was " + why +
                            "; it was dropped and must be fetched again");
  };
  Header h{};
  if (got != data.size() || data.size() < sizeof h) return corrupt("truncated");
  std::memcpy(&h, data.data(), sizeof h);
  if (std::memcmp(h.magic, kMagic, sizeof kMagic - 1) != 0) return corrupt("not a NavMark tile");
  if (h.magic[7] != kMagic[7]) return corrupt("written by another NavMark version");
  if (h.payload_bytes != data.size() - sizeof h) return corrupt("truncated");
  const char* payload = data.data() + sizeof h;
  if (EntryChecksum(h, payload, h.payload_bytes) != h.checksum)
    return corrupt("corrupt (checksum mismatch)");
  common::TileId named{};
  uint64_t named_key = 0;
  if (!ParseEntryPath(p, &named, &named_key) || named.z != h.z || named.x != h.x ||
      named.y != h.y || named_key != h.query_key) {
    return corrupt("another tile's or query's entry (its file name does not match its content)");
  }
  CachedTile out;
  if (!out.response.ParseFromArray(payload, static_cast<int>(h.payload_bytes))) {
    return corrupt("unreadable");
  }
  const auto& rt = out.response.tile();
  if (static_cast<int>(rt.z()) != h.z || rt.x() != h.x || rt.y() != h.y) {
    return corrupt("inconsistent (its reply is for another tile)");
  }
  out.fetched_unix = h.fetched_unix;
  if (touch) {
    // The access time is the LRU clock; set it explicitly (noatime mounts do not).
    const struct timespec times[2] = {{0, UTIME_NOW}, {0, UTIME_OMIT}};
    utimensat(AT_FDCWD, p.c_str(), times, 0);
    std::lock_guard<std::mutex> lock(mu_);
    if (auto it = entries_.find(p.string()); it != entries_.end()) it->second.last_use_ns = NowNs();
  }
  return out;
}

StatusOr<CachedTile> TileCache::Get(const common::TileId& tile, const v1::TileQuery& q) {
  return ReadEntry(PathFor(tile, QueryKey(q)), /*touch=*/true);
}

Status TileCache::WriteEntry(const fs::path& p, const v1::GetTileResponse& r, int64_t fetched) {
  const std::string payload = r.SerializeAsString();
  Header h{};
  std::memcpy(h.magic, kMagic, sizeof kMagic);
  h.payload_bytes = payload.size();
  h.fetched_unix = fetched;
  common::TileId named{};
  if (!ParseEntryPath(p, &named, &h.query_key)) {
    return common::Internal("cache path " + p.string() + " is not DIR/z/x/y-KEY.tile");
  }
  h.z = static_cast<int32_t>(r.tile().z()), h.x = r.tile().x(), h.y = r.tile().y();
  if (named.z != h.z || named.x != h.x || named.y != h.y) {
    return common::Internal("cache entry for tile " + std::to_string(h.z) + "/" +
                            std::to_string(h.x) + "/" + std::to_string(h.y) +
                            " would be written as " + p.string());
  }
  h.checksum = EntryChecksum(h, payload.data(), payload.size());
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  if (ec) {
    errno = ec.value();
    return Errno("cannot create " + p.parent_path().string());
  }
  static thread_local std::mt19937_64 rng(std::random_device{}());
  const fs::path tmp =
      p.string() + ".tmp." + std::to_string(getpid()) + "." + std::to_string(rng());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) return Errno("cannot create " + tmp.string());
  Status s = WriteAll(fd, reinterpret_cast<const char*>(&h), sizeof h, tmp.string());
  if (s.ok()) s = WriteAll(fd, payload.data(), payload.size(), tmp.string());
  if (s.ok() && ::fsync(fd) != 0) s = Errno("cannot fsync " + tmp.string());
  ::close(fd);
  if (s.ok() && ::rename(tmp.c_str(), p.c_str()) != 0)
    s = Errno("cannot rename into " + p.string());
  if (!s.ok()) {
    fs::remove(tmp, ec);
    return s;
  }
  // The rename is durable once the folder is.
  const int dfd = ::open(p.parent_path().c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  std::lock_guard<std::mutex> lock(mu_);
  const int64_t size = static_cast<int64_t>(sizeof h + payload.size());
  auto& e = entries_[p.string()];
  total_ += size - e.bytes;
  e = {size, NowNs()};
  Evict();
  return common::OkStatus();
}

Status TileCache::Put(const v1::GetTileResponse& r, const v1::TileQuery& q, int64_t fetched) {
  if (r.not_modified())
    return common::InvalidArgument("a not-modified reply has no content to cache");
  const common::TileId t{static_cast<int>(r.tile().z()), r.tile().x(), r.tile().y()};
  NAVMARK_RETURN_IF_ERROR(common::ValidateTile(t));
  return WriteEntry(PathFor(t, QueryKey(q)), r, fetched);
}

Status TileCache::Touch(const common::TileId& tile, const v1::TileQuery& q, int64_t fetched) {
  const fs::path p = PathFor(tile, QueryKey(q));
  NAVMARK_ASSIGN_OR_RETURN(auto cached, ReadEntry(p, false));
  return WriteEntry(p, cached.response, fetched);
}

std::vector<CacheEntryInfo> TileCache::List() {
  std::vector<std::string> paths;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [p, u] : entries_) paths.push_back(p);
  }
  std::vector<CacheEntryInfo> out;
  for (const auto& p : paths) {
    auto e = ReadEntry(p, false);
    if (!e.ok()) continue;
    CacheEntryInfo info;
    const auto& r = e->response;
    info.tile = {static_cast<int>(r.tile().z()), r.tile().x(), r.tile().y()};
    const std::string stem = fs::path(p).stem().string();
    info.query_key = stem.substr(stem.find('-') + 1);
    info.etag = r.etag();
    info.fetched_unix = e->fetched_unix;
    info.bytes = static_cast<int64_t>(fs::file_size(p));
    info.landmarks = r.landmarks().id_size();
    info.path = p;
    out.push_back(std::move(info));
  }
  return out;
}

VerifyReport TileCache::Verify() {
  VerifyReport rep;
  std::vector<std::string> paths;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const auto& [p, u] : entries_) paths.push_back(p);
  }
  for (const auto& p : paths) {
    auto e = ReadEntry(p, false);
    if (e.ok()) {
      ++rep.entries;
      std::error_code ec;
      rep.bytes += static_cast<int64_t>(fs::file_size(p, ec));
    } else if (e.status().code() == common::StatusCode::kDataLoss) {
      ++rep.corrupt_dropped;
    }
  }
  return rep;
}

Status TileCache::Clear() {
  std::lock_guard<std::mutex> lock(mu_);
  std::error_code ec;
  for (const auto& [p, u] : entries_) fs::remove(p, ec);
  entries_.clear();
  total_ = 0;
  return common::OkStatus();
}

}  // namespace navmark::client::cache
