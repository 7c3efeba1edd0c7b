# libFuzzer targets for the file readers (scripts/fuzz.sh builds them with clang
# and runs each for a bounded time). Built only with -DWRINKLE_BUILD_FUZZERS=ON.
# The readers live in core, io, capture, model/ (the face model file) and detect/ (the landmark model
# cache), which depend on nothing else in the library, so the fuzzers compile just those sources (a
# fraction of the build).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "WRINKLE_BUILD_FUZZERS needs clang (CXX=clang++)")
endif()
set(src ${PROJECT_SOURCE_DIR}/libwrinkle/src)
file(GLOB WRINKLE_FUZZ_LIB_SOURCES CONFIGURE_DEPENDS ${src}/core/*.cpp ${src}/io/*.cpp ${src}/capture/*.cpp
  ${src}/model/face_model.cpp ${src}/model/face_model_io.cpp ${src}/detect/landmark_model_cache.cpp)
if(NOT WRINKLE_HAVE_OPENNI2)
  list(FILTER WRINKLE_FUZZ_LIB_SOURCES EXCLUDE REGEX ".*/openni2_[a-z_]*\\.cpp$")
endif()
add_library(wrinkle_fuzz_readers STATIC ${WRINKLE_FUZZ_LIB_SOURCES})
target_include_directories(wrinkle_fuzz_readers PUBLIC ${PROJECT_SOURCE_DIR}/libwrinkle/include
  ${PROJECT_BINARY_DIR}/libwrinkle/include ${src})
target_link_libraries(wrinkle_fuzz_readers PUBLIC Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  OpenEXR::OpenEXR OpenMeshCore Threads::Threads PNG::PNG JPEG::JPEG ${CMAKE_DL_LIBS})
target_compile_options(wrinkle_fuzz_readers PUBLIC -fsanitize=fuzzer-no-link)
if(WRINKLE_HAVE_OPENNI2)
  target_include_directories(wrinkle_fuzz_readers PRIVATE ${OPENNI2_INCLUDE_DIR})
  target_link_libraries(wrinkle_fuzz_readers PUBLIC ${OPENNI2_LIBRARY})
endif()

file(GLOB WRINKLE_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(fsrc ${WRINKLE_FUZZ_SOURCES})
  get_filename_component(name ${fsrc} NAME_WE)
  add_executable(${name} ${fsrc})
  target_link_libraries(${name} PRIVATE wrinkle_fuzz_readers)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
