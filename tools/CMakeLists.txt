# Thin command-line tools. Each folder tools/<tool>/ is one executable made of
# its .cpp files (main.cpp + one file per subcommand); tools/common is shared
# CLI plumbing (error -> exit code, progress bar), never algorithms.
find_package(CLI11 REQUIRED CONFIG)

add_library(wrinkle_cli STATIC common/cli_common.cpp)
target_include_directories(wrinkle_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(wrinkle_cli PUBLIC wrinkle::wrinkle CLI11::CLI11)
wrinkle_set_warnings(wrinkle_cli)

set(WRINKLE_TOOLS wrinkle-extract wrinkle-synth face-track facelab wrinkle-model)
foreach(tool ${WRINKLE_TOOLS})
  file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/*.cpp)
  if(tool_sources)
    add_executable(${tool} ${tool_sources})
    target_link_libraries(${tool} PRIVATE wrinkle_cli)
    set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tools)
    wrinkle_set_warnings(${tool})
    install(TARGETS ${tool} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()
endforeach()
