# npm packages for the animation viewer (issue 22), installed into the build tree at
# configure time: three.js (copied into every viewer.html, nothing is fetched when a
# viewer is opened) and the Khronos glTF validator (tests only). Both are optional:
# without npm or the registry the viewer is not written (face-track says why) and the
# tests that need them skip with a reason. Versions are pinned; three 0.149 is the
# last release with a classic-script build (build/three.min.js) that inlines into one
# HTML file.
set(WRINKLE_NPM_DIR ${PROJECT_BINARY_DIR}/npm)
set(WRINKLE_THREEJS_VERSION 0.149.0)
set(WRINKLE_GLTF_VALIDATOR_VERSION 2.0.0-dev.3.10)
set(WRINKLE_THREEJS_FILE ${WRINKLE_NPM_DIR}/node_modules/three/build/three.min.js)
set(WRINKLE_GLTF_VALIDATOR_DIR ${WRINKLE_NPM_DIR}/node_modules/gltf-validator)
option(WRINKLE_WITH_NPM "Install three.js and gltf-validator from npm into the build tree" ON)
find_program(WRINKLE_NPM npm)
find_program(WRINKLE_NODE node)
# A failed install (offline, registry down) is not retried on every reconfigure of this
# build folder: delete WRINKLE_NPM_FAILED from the cache (or the folder) to try again.
if(WRINKLE_WITH_NPM AND WRINKLE_NPM AND NOT WRINKLE_NPM_FAILED AND (NOT EXISTS ${WRINKLE_THREEJS_FILE} OR NOT EXISTS ${WRINKLE_GLTF_VALIDATOR_DIR}/package.json))
  message(STATUS "libwrinkle: npm install three@${WRINKLE_THREEJS_VERSION} gltf-validator@${WRINKLE_GLTF_VALIDATOR_VERSION} into ${WRINKLE_NPM_DIR}")
  file(MAKE_DIRECTORY ${WRINKLE_NPM_DIR})
  execute_process(
    COMMAND ${WRINKLE_NPM} install --prefix ${WRINKLE_NPM_DIR} --no-audit --no-fund --no-save --loglevel=error
            three@${WRINKLE_THREEJS_VERSION} gltf-validator@${WRINKLE_GLTF_VALIDATOR_VERSION}
    RESULT_VARIABLE npm_result OUTPUT_VARIABLE npm_out ERROR_VARIABLE npm_out TIMEOUT 300)
  if(NOT npm_result EQUAL 0)
    message(STATUS "libwrinkle: npm install failed (${npm_result}): ${npm_out}")
    set(WRINKLE_NPM_FAILED ON CACHE INTERNAL "npm install of the viewer packages failed in this build folder")
  endif()
endif()
if(EXISTS ${WRINKLE_THREEJS_FILE})
  set(WRINKLE_HAVE_THREEJS ON)
  message(STATUS "libwrinkle: three.js for viewer.html: ${WRINKLE_THREEJS_FILE}")
else()
  set(WRINKLE_HAVE_THREEJS OFF)
  message(STATUS "libwrinkle: three.js not found (npm missing or offline): face-track writes no viewer.html")
endif()
