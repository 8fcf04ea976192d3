// The onboard cache's entry reader (client/cache/tile_cache.h) on any file at an entry's name:
// the first byte picks raw (the rest is the file) or overlay (a sound entry written by Put, with
// the rest applied as (offset, byte) changes, so every header field and the payload are hit).
// A read either returns exactly the tile that was put, or fails and drops the entry: a changed
// entry is never served.
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "client/cache/tile_cache.h"
#include "fuzz/fuzz_support.h"

namespace {
using namespace navmark;

struct Fixture {
  std::unique_ptr<client::cache::TileCache> cache;
  common::TileId tile{15, 7712, 11400};
  v1::TileQuery query;
  v1::GetTileResponse reply;
  std::string path, sound;  // the entry's file, and its bytes as Put wrote them
};

Fixture& F() {
  static Fixture f = [] {
    Fixture f;
    auto c = client::cache::TileCache::Open(fuzz::ScratchDir() + "/cache", 64 << 20);
    fuzz::Check(c.ok(), "cannot open a cache");
    f.cache = std::move(*c);
    f.query.set_kind(v1::DESCRIPTOR_KIND_BRISK);
    f.query.set_k(20);
    f.reply.mutable_tile()->set_z(15);
    f.reply.mutable_tile()->set_x(7712), f.reply.mutable_tile()->set_y(11400);
    f.reply.set_etag("\"0123456789abcdef01234567\"");
    auto* l = f.reply.mutable_landmarks();
    for (int i = 0; i < 20; ++i) {
      l->add_id(1000 + i);
      l->add_lat_deg(47.3 + i * 1e-4), l->add_lon_deg(-97.6 + i * 1e-4);
      l->add_height_m(480), l->add_abs_scale_m(6.5f), l->add_orientation_deg(12.f * i);
      l->add_response(40.f + i), l->add_sigma_h_m(1.5f), l->add_sigma_v_m(2.5f);
      l->add_source_id(1);
    }
    l->set_navrank(std::string(20, '\x80'));
    l->set_descriptor_bytes(4);
    l->set_descriptors(std::string(80, '\x5a'));
    fuzz::Check(f.cache->Put(f.reply, f.query, 1700000000).ok(), "cannot put the seed entry");
    const auto entries = f.cache->List();
    fuzz::Check(entries.size() == 1, "the seed entry is not listed");
    f.path = entries[0].path.string();
    f.sound = fuzz::ReadFileOrDie(f.path);
    return f;
  }();
  return f;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  Fixture& f = F();
  // Raw: the sound entry itself; overlay: one change at the payload's first byte.
  fuzz::WriteSeedsIfAsked({std::string(1, '\0') + f.sound, std::string("\1\x40\0\x01", 4)});
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  Fixture& f = F();
  std::string file;
  if (data[0] & 1) {
    file = f.sound;
    for (size_t i = 1; i + 3 <= size; i += 3) {
      uint16_t at;
      std::memcpy(&at, data + i, 2);
      file[at % file.size()] = static_cast<char>(data[i + 2]);
    }
  } else {
    file.assign(reinterpret_cast<const char*>(data + 1), size - 1);
  }
  fuzz::WriteFileOrDie(f.path, file);
  auto got = f.cache->Get(f.tile, f.query);
  if (got.ok()) {
    fuzz::Check(file == f.sound, "a changed entry was served");
    fuzz::Check(got->response.SerializeAsString() == f.reply.SerializeAsString() &&
                    got->fetched_unix == 1700000000,
                "an entry read back differs from what was put");
  } else {
    fuzz::Check(got.status().code() == common::StatusCode::kDataLoss ||
                    got.status().code() == common::StatusCode::kNotFound,
                "a bad entry reported as something other than DATA_LOSS");
  }
  return 0;
}
