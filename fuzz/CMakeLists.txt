# libFuzzer targets: every reader of outside bytes (RPC requests, resume tokens, the tokens
# file, the server's config file, the flight journal, onboard cache entries, flight folders). scripts/fuzz.sh builds them
# with clang and runs them; docs/development.md, "Fuzzing".
add_library(navmark_fuzz_support STATIC fuzz_support.cc)
target_include_directories(navmark_fuzz_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(navmark_fuzz_support PUBLIC navmark_common)

add_custom_target(navmark_fuzzers)
function(navmark_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE navmark_fuzz_support ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(navmark_fuzzers ${name})
endfunction()

navmark_fuzzer(fuzz_requests navmark_service)
navmark_fuzzer(fuzz_resume_token navmark_service)
navmark_fuzzer(fuzz_tokens_file navmark_service)
navmark_fuzzer(fuzz_server_config navmark_service)
navmark_fuzzer(fuzz_flight_journal navmark_client_recorder xxhash)
navmark_fuzzer(fuzz_tile_cache_entry navmark_client_cache)
navmark_fuzzer(fuzz_flight_folder navmark_flight)
