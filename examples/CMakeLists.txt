# Small numbered programs, one concept each; built and run by the test suite.
file(GLOB WRINKLE_EXAMPLES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/[0-9][0-9]_*.cpp)
foreach(src ${WRINKLE_EXAMPLES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(example_${name} ${src})
  target_link_libraries(example_${name} PRIVATE wrinkle::wrinkle)
  wrinkle_set_warnings(example_${name})
  if(WRINKLE_BUILD_TESTS)
    add_test(NAME example.${name} COMMAND example_${name} ${PROJECT_BINARY_DIR}/example_out)
  endif()
endforeach()

# examples/consumer is a separate CMake project that uses find_package(wrinkle);
# the test installs libwrinkle into a staging prefix and builds it against that.
if(WRINKLE_BUILD_TESTS)
  add_test(NAME example.consumer
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
  set_tests_properties(example.consumer PROPERTIES TIMEOUT 600)
endif()
