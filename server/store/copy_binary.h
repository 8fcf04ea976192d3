// Streams rows to PostgreSQL with COPY ... FROM STDIN (FORMAT binary): the fastest bulk path
// libpq offers, and no text formatting of floats or bytea.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include "server/store/connection.h"

namespace navmark::server::store {

class CopyBinaryWriter {
 public:
  explicit CopyBinaryWriter(Connection& conn, size_t flush_bytes = 1 << 20)
      : conn_(conn), flush_bytes_(flush_bytes) {}

  // Sends `copy_sql` (which must say FROM STDIN (FORMAT binary)) and the file header.
  Status Begin(const std::string& copy_sql);
  void StartRow(int16_t fields);
  // One field each, with its length prefix, in the column's binary format.
  void Int2(int16_t v);
  void Int4(int32_t v);
  void Int8(int64_t v);
  void Float4(float v);
  void Float8(double v);
  void Bytes(const void* data, int32_t size);
  void Null();
  // Sends the buffer when it is larger than the flush size.
  Status MaybeFlush();
  // Sends the trailer and ends the COPY; the server's verdict (constraint errors) comes here.
  Status Finish();

  int64_t rows() const { return rows_; }
  // Wall time spent inside libpq sending data and waiting for the server's verdict.
  double io_seconds() const { return io_seconds_; }

 private:
  void Raw(const void* p, size_t n);
  void Put16(uint16_t v);
  void Put32(uint32_t v);
  void Put64(uint64_t v);
  Status Flush();
  Connection& conn_;
  size_t flush_bytes_;
  std::vector<char> buf_;
  int64_t rows_ = 0;
  double io_seconds_ = 0;
};

}  // namespace navmark::server::store
