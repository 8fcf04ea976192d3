// SHA-256 (OpenSSL's EVP) for migration checksums, source fingerprints and etags: the ground
// side's one digest, apart from the rasters (geodata/) so that the store and the server link no
// GDAL or PROJ for it.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <string_view>

#include "common/status.h"

namespace navmark::digest {

// Incremental SHA-256.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(const void* data, size_t size);
  void Update(std::string_view s) { Update(s.data(), s.size()); }
  // Lower-case hex of the digest; the object may not be updated afterwards.
  std::string HexDigest();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

std::string Sha256Hex(std::string_view data);
// Hashes a whole file, reading it in chunks.
common::StatusOr<std::string> Sha256File(const std::string& path);

}  // namespace navmark::digest
