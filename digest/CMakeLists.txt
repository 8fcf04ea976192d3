# SHA-256 for the ground side (migration checksums, source fingerprints, etags): OpenSSL only.
add_library(navmark_digest STATIC sha256.cc)
target_link_libraries(navmark_digest PUBLIC navmark_common PRIVATE OpenSSL::Crypto)
