# libFuzzer targets for the file readers (scripts/fuzz.sh builds them with clang
# and runs each for a bounded time). Built only with -DWRINKLE_BUILD_FUZZERS=ON.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "WRINKLE_BUILD_FUZZERS needs clang (CXX=clang++)")
endif()
file(GLOB WRINKLE_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${WRINKLE_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE wrinkle::wrinkle)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
