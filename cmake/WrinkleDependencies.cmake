# All third-party dependencies come from Debian 12 packages (scripts/setup-deps.sh).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs calib3d)
# libwrinkle links these OpenCV modules; imgcodecs only through its codec plugin
# (libwrinkle/plugins/cvcodecs), because it pulls in ~140 libraries (GDAL, DICOM,
# proj, ...) whose loading dominated every tool's start-up. PNG and JPEG are read
# and written with libpng and libjpeg directly (which dlib links anyway).
set(WRINKLE_OPENCV_LIBS opencv_core opencv_imgproc opencv_calib3d)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(nanoflann REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenMesh REQUIRED CONFIG)   # targets OpenMeshCore, OpenMeshTools
find_package(TinyGLTF REQUIRED CONFIG)   # target TinyGLTF::TinyGLTF (glTF 2.0 export)

set(WRINKLE_HAVE_DLIB OFF)
if(WRINKLE_WITH_DLIB)
  find_package(dlib QUIET)
  if(dlib_FOUND)
    set(WRINKLE_HAVE_DLIB ON)
  endif()
endif()
add_feature_info(dlib WRINKLE_HAVE_DLIB "68-point face landmarks from photos (libdlib-dev + libdlib-data)")

set(WRINKLE_HAVE_OPENNI2 OFF)
if(WRINKLE_WITH_OPENNI2)
  find_path(OPENNI2_INCLUDE_DIR OpenNI.h PATH_SUFFIXES openni2)
  find_library(OPENNI2_LIBRARY NAMES OpenNI2)
  if(OPENNI2_INCLUDE_DIR AND OPENNI2_LIBRARY)
    set(WRINKLE_HAVE_OPENNI2 ON)
  endif()
endif()
add_feature_info(OpenNI2 WRINKLE_HAVE_OPENNI2 "RGB-D capture from OpenNI2 devices and .oni files (libopenni2-dev)")
message(STATUS "libwrinkle: OpenNI2 requested=${WRINKLE_WITH_OPENNI2} found=${WRINKLE_HAVE_OPENNI2}; dlib found=${WRINKLE_HAVE_DLIB}")

# Warnings for the project's own targets.
function(wrinkle_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra)
  if(WRINKLE_WARNINGS_AS_ERRORS)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(WRINKLE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
