#include "server/store/copy_binary.h"

#include <arpa/inet.h>

#include <cstring>

#include "common/stopwatch.h"

namespace navmark::server::store {
namespace {}  // namespace

void CopyBinaryWriter::Raw(const void* p, size_t n) {
  const char* c = static_cast<const char*>(p);
  buf_.insert(buf_.end(), c, c + n);
}

Status CopyBinaryWriter::Begin(const std::string& copy_sql) {
  const common::Stopwatch t;
  NAVMARK_RETURN_IF_ERROR(conn_.BeginCopyIn(copy_sql));
  io_seconds_ += t.Seconds();
  static const char kSignature[] = "PGCOPY\n\377\r\n";  // 11 bytes incl. the trailing NUL
  Raw(kSignature, 11);
  Put32(0);  // flags
  Put32(0);  // header extension length
  return common::OkStatus();
}

void CopyBinaryWriter::Put16(uint16_t v) {
  v = htons(v);
  Raw(&v, 2);
}
void CopyBinaryWriter::Put32(uint32_t v) {
  v = htonl(v);
  Raw(&v, 4);
}
void CopyBinaryWriter::Put64(uint64_t v) {
  v = htobe64(v);
  Raw(&v, 8);
}

void CopyBinaryWriter::StartRow(int16_t fields) {
  Put16(static_cast<uint16_t>(fields));
  ++rows_;
}

void CopyBinaryWriter::Int2(int16_t v) {
  Put32(2);
  Put16(static_cast<uint16_t>(v));
}
void CopyBinaryWriter::Int4(int32_t v) {
  Put32(4);
  Put32(static_cast<uint32_t>(v));
}
void CopyBinaryWriter::Int8(int64_t v) {
  Put32(8);
  Put64(static_cast<uint64_t>(v));
}
void CopyBinaryWriter::Float4(float v) {
  uint32_t u;
  std::memcpy(&u, &v, 4);
  Put32(4);
  Put32(u);
}
void CopyBinaryWriter::Float8(double v) {
  uint64_t u;
  std::memcpy(&u, &v, 8);
  Put32(8);
  Put64(u);
}
void CopyBinaryWriter::Bytes(const void* data, int32_t size) {
  Put32(static_cast<uint32_t>(size));
  Raw(data, static_cast<size_t>(size));
}
void CopyBinaryWriter::Null() { Put32(0xffffffffu); }

Status CopyBinaryWriter::Flush() {
  if (buf_.empty()) return common::OkStatus();
  const common::Stopwatch t;
  Status s = conn_.PutCopyData(buf_.data(), buf_.size());
  io_seconds_ += t.Seconds();
  buf_.clear();
  return s;
}

Status CopyBinaryWriter::MaybeFlush() {
  if (buf_.size() < flush_bytes_) return common::OkStatus();
  return Flush();
}

Status CopyBinaryWriter::Finish() {
  Put16(0xffff);  // trailer
  NAVMARK_RETURN_IF_ERROR(Flush());
  const common::Stopwatch t;
  Status s = conn_.EndCopyIn();
  io_seconds_ += t.Seconds();
  return s;
}

}  // namespace navmark::server::store
