# The libFuzzer build (-DZC_FUZZ=ON, docs/testing.md): every project source is compiled with
# coverage feedback and the address and undefined-behaviour sanitizers, so the fuzz_* targets in
# fuzz/ see and check the code they reach. Undefined behaviour aborts (no recovery) so that the
# fuzzer records it as a crash instead of printing a line and going on.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ZC_FUZZ needs clang (libFuzzer): configure with "
    "-DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++")
endif()
if(ZC_SANITIZE OR ZC_TSAN)
  message(FATAL_ERROR "ZC_FUZZ brings its own sanitizers: leave ZC_SANITIZE and ZC_TSAN off")
endif()
# The codec's AVX2 clones pass 8-float vectors between inline functions; clang refuses that in
# the clone built without AVX ("changes the ABI") unless every clone has AVX.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND ZC_ARCH STREQUAL "x86-64-v2")
  message(FATAL_ERROR "ZC_FUZZ needs -DZC_ARCH=x86-64-v3 (AVX2): clang cannot build the codec's "
    "vector clones for x86-64-v2")
endif()
set(ZC_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined
  -fno-omit-frame-pointer)
add_compile_options(-fsanitize=fuzzer-no-link ${ZC_FUZZ_SANITIZERS})
add_link_options(${ZC_FUZZ_SANITIZERS})
# The codec's vector kernels use GCC's __builtin_shuffle, which clang lacks: an element-wise
# equivalent is included in every C++ file of this build (and of no other).
add_compile_options(
  "$<$<COMPILE_LANGUAGE:CXX>:SHELL:-include ${PROJECT_SOURCE_DIR}/fuzz/gcc_vector_compat.h>")
# Boost 1.74's Asio looks for the Coroutines TS macro, which clang's C++20 mode does not define.
add_compile_definitions(BOOST_ASIO_HAS_CO_AWAIT=1 BOOST_ASIO_HAS_STD_COROUTINE=1)
