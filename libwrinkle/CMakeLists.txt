# The library: one target, one stage per module (see README "Modules").
# Sources are globbed so that each module's files can be added without touching
# this file; CONFIGURE_DEPENDS re-globs on every build.
file(GLOB_RECURSE WRINKLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
file(GLOB_RECURSE WRINKLE_PUBLIC_HEADERS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/include/wrinkle/*.hpp)

# The dlib and OpenNI2 backends compile only when found.
if(NOT WRINKLE_HAVE_DLIB)
  list(FILTER WRINKLE_SOURCES EXCLUDE REGEX ".*/dlib_[a-z_]*\\.cpp$")
endif()
if(NOT WRINKLE_HAVE_OPENNI2)
  list(FILTER WRINKLE_SOURCES EXCLUDE REGEX ".*/openni2_[a-z_]*\\.cpp$")
endif()

configure_file(config.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/include/wrinkle/config.hpp @ONLY)

# The animation viewer's page (src/blendshape/viewer.html) is compiled in as a string.
set(WRINKLE_VIEWER_TEMPLATE ${CMAKE_CURRENT_SOURCE_DIR}/src/blendshape/viewer.html)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${WRINKLE_VIEWER_TEMPLATE})
file(READ ${WRINKLE_VIEWER_TEMPLATE} WRINKLE_VIEWER_HTML)
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_template.inc.tmp
     "// Generated from src/blendshape/viewer.html by CMake.\nR\"WRINKLEVIEWER(${WRINKLE_VIEWER_HTML})WRINKLEVIEWER\"\n")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_template.inc.tmp
               ${CMAKE_CURRENT_BINARY_DIR}/generated/viewer_template.inc COPYONLY)

add_library(wrinkle ${WRINKLE_SOURCES})
# Where face-track finds three.js for viewer.html when WRINKLE_THREEJS is not set (build tree; installed copy below).
target_compile_definitions(wrinkle PRIVATE WRINKLE_THREEJS_BUILD_FILE="${WRINKLE_THREEJS_FILE}"
                                           WRINKLE_THREEJS_INSTALL_FILE="${CMAKE_INSTALL_FULL_DATADIR}/libwrinkle/three.min.js")
if(WRINKLE_HAVE_THREEJS)
  install(FILES ${WRINKLE_THREEJS_FILE} ${WRINKLE_NPM_DIR}/node_modules/three/LICENSE
          DESTINATION ${CMAKE_INSTALL_DATADIR}/libwrinkle)
endif()
add_library(wrinkle::wrinkle ALIAS wrinkle)
set_target_properties(wrinkle PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
                                         POSITION_INDEPENDENT_CODE ON EXPORT_NAME wrinkle)
target_include_directories(wrinkle
  PUBLIC  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
          $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>
          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_compile_features(wrinkle PUBLIC cxx_std_17)
# Eigen, OpenCV and nlohmann-json appear in public headers; everything else stays private.
target_link_libraries(wrinkle
  PUBLIC  Eigen3::Eigen ${WRINKLE_OPENCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE PNG::PNG JPEG::JPEG ${CMAKE_DL_LIBS} nanoflann::nanoflann Ceres::ceres OpenEXR::OpenEXR OpenMeshCore OpenMeshTools TinyGLTF::TinyGLTF)
target_include_directories(wrinkle SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
if(WRINKLE_HAVE_DLIB)
  target_link_libraries(wrinkle PRIVATE dlib::dlib)
endif()
if(WRINKLE_HAVE_OPENNI2)
  target_include_directories(wrinkle PRIVATE ${OPENNI2_INCLUDE_DIR})
  target_link_libraries(wrinkle PRIVATE ${OPENNI2_LIBRARY})
endif()
wrinkle_set_warnings(wrinkle)

# The image codec plugin (src/io/codec_plugin_abi.hpp): OpenCV's imgcodecs for the
# formats other than PNG and JPEG, dlopen()ed by libwrinkle on first need from the
# folder of libwrinkle.so (the build tree's or the install tree's).
add_library(wrinkle_cvcodecs MODULE plugins/cvcodecs/cvcodecs_plugin.cpp)
set_target_properties(wrinkle_cvcodecs PROPERTIES PREFIX "lib" OUTPUT_NAME wrinkle_cvcodecs
                                                  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(wrinkle_cvcodecs PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(wrinkle_cvcodecs SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(wrinkle_cvcodecs PRIVATE opencv_core opencv_imgcodecs)
wrinkle_set_warnings(wrinkle_cvcodecs)
add_dependencies(wrinkle wrinkle_cvcodecs)  # whatever links libwrinkle can read every format
install(TARGETS wrinkle_cvcodecs LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/io/codec_plugin.cpp PROPERTIES COMPILE_DEFINITIONS
  "WRINKLE_PLUGIN_BUILD_DIR=\"${CMAKE_CURRENT_BINARY_DIR}\";WRINKLE_PLUGIN_INSTALL_DIR=\"${CMAKE_INSTALL_FULL_LIBDIR}\"")
# where model/default_data.cpp looks for the repository's defaults (data/): the source
# tree, then the install prefix (WRINKLE_DEFAULTS_DIR overrides both at run time)
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/model/default_data.cpp PROPERTIES COMPILE_DEFINITIONS
  "WRINKLE_SOURCE_DATA_DIR=\"${PROJECT_SOURCE_DIR}/data\";WRINKLE_INSTALL_DATA_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/wrinkle\"")

# --- install + package config so that find_package(wrinkle CONFIG) works -----
include(CMakePackageConfigHelpers)
install(TARGETS wrinkle EXPORT wrinkleTargets
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/wrinkle DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/wrinkle)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/include/wrinkle/config.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/wrinkle)
set(WRINKLE_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/wrinkle)
install(EXPORT wrinkleTargets NAMESPACE wrinkle:: DESTINATION ${WRINKLE_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/wrinkleConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/wrinkleConfig.cmake INSTALL_DESTINATION ${WRINKLE_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/wrinkleConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/wrinkleConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/wrinkleConfigVersion.cmake
        DESTINATION ${WRINKLE_CMAKE_DIR})
