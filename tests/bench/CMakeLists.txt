# Benchmarks: run on demand (scripts/bench.sh), never by ctest. Each prints its
# figures and ratios against a baseline measured in the same run.
file(GLOB WRINKLE_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
foreach(src ${WRINKLE_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE wrinkle::wrinkle opencv_imgcodecs)  # some read inputs with cv::imread
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests ${PROJECT_SOURCE_DIR}/libwrinkle/src)
  target_compile_definitions(${name} PRIVATE WRINKLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             WRINKLE_TOOLS_DIR="${PROJECT_BINARY_DIR}/tools"
                                             WRINKLE_BUILD_DIR="${PROJECT_BINARY_DIR}")
  wrinkle_set_warnings(${name})
endforeach()
