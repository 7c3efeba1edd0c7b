# One GoogleTest executable per tests/<module>_test.cpp, registered with ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

file(GLOB WRINKLE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${WRINKLE_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  # opencv_imgcodecs: tests compare libwrinkle's image I/O with cv::imread and make inputs with it
  target_link_libraries(${name} PRIVATE wrinkle::wrinkle opencv_imgcodecs GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/libwrinkle/src)
  target_compile_definitions(${name} PRIVATE
    WRINKLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    WRINKLE_TOOLS_DIR="${PROJECT_BINARY_DIR}/tools"
    WRINKLE_BUILD_DIR="${PROJECT_BINARY_DIR}")
  wrinkle_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endforeach()

if(WRINKLE_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
