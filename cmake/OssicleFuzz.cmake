# libFuzzer targets for the readers of user input (tests/fuzz/), each run for a bounded
# time as a ctest test. libFuzzer is clang's, so OSSICLE_FUZZ defaults to ON only when the
# compiler is clang and sanitizers are on (the README's sanitizer build); with gcc the
# option is refused rather than silently building nothing.
#
#   ossicle_fuzz_target(<name> SECONDS <s> LIBRARIES <lib>... [DICTIONARY <file>]
#                       [SEEDS <dir>...])
#
# builds tests/fuzz/fuzz_<name>.cpp as fuzz_<name> and registers the test Fuzz.<name>: the
# fuzzer starts from the committed seeds tests/fuzz/corpus/<name>/ (read only: libFuzzer
# writes new inputs to the first corpus directory only, which is in the build tree, as are
# crash artifacts) and any further SEEDS directories of the source tree (the bundled
# models, read where they are rather than copied), with the dictionary tests/fuzz/<file>
# if given, and fails on any
# crash, sanitizer report, leak, input slower than 5 s or use of more than 2 GB.
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND OSSICLE_SANITIZE)
  set(fuzz_default ON)
else()
  set(fuzz_default OFF)
endif()
option(OSSICLE_FUZZ "Build the libFuzzer targets and run each for a bounded time in ctest" ${fuzz_default})
if(OSSICLE_FUZZ AND NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "OSSICLE_FUZZ needs clang (libFuzzer); configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# The libraries whose code the fuzzers exercise get libFuzzer's coverage instrumentation;
# without it the fuzzer would see only its own harness and search blind.
function(ossicle_fuzz_instrument)
  if(OSSICLE_FUZZ)
    foreach(target ${ARGN})
      target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
    endforeach()
  endif()
endfunction()

# The fuzzers' seed under ctest: fixed, so that a run of the test suite is reproducible
# and a finding can be replayed; 0 gives libFuzzer's own random seed each run. Longer
# exploratory runs are for by hand: build-asan/tests/fuzz/fuzz_<name> -max_total_time=3600.
set(OSSICLE_FUZZ_SEED 1 CACHE STRING "libFuzzer -seed for the Fuzz.* tests (0: random each run)")

function(ossicle_fuzz_target name)
  cmake_parse_arguments(ARG "" "SECONDS;DICTIONARY" "LIBRARIES;SEEDS" ${ARGN})
  if(NOT OSSICLE_FUZZ)
    return()
  endif()
  set(target fuzz_${name})
  add_executable(${target} ${PROJECT_SOURCE_DIR}/tests/fuzz/${target}.cpp)
  target_link_libraries(${target} PRIVATE ${ARG_LIBRARIES})
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
  ossicle_warnings(${target})
  set(work ${CMAKE_CURRENT_BINARY_DIR}/fuzz_work/${name})
  file(MAKE_DIRECTORY ${work}/corpus)
  set(seeds "")
  foreach(dir ${ARG_SEEDS})
    list(APPEND seeds ${PROJECT_SOURCE_DIR}/${dir})
  endforeach()
  set(dictionary "")
  if(ARG_DICTIONARY)
    set(dictionary -dict=${PROJECT_SOURCE_DIR}/tests/fuzz/${ARG_DICTIONARY})
  endif()
  add_test(NAME Fuzz.${name}
           COMMAND ${target} -seed=${OSSICLE_FUZZ_SEED} -max_total_time=${ARG_SECONDS} -timeout=5 -rss_limit_mb=2048
                   -max_len=65536 -print_final_stats=1
                   ${dictionary} -artifact_prefix=${work}/
                   ${work}/corpus ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/${name} ${seeds})
  # a fuzz run is long and CPU-bound: let ctest schedule it against the others
  set_tests_properties(Fuzz.${name} PROPERTIES TIMEOUT 600 PROCESSORS 1 LABELS fuzz)
endfunction()
