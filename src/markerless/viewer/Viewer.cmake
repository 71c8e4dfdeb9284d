# Included by pipeline/CMakeLists.txt (the custom command must live where its output is compiled).
# The browser side of `markerless view` (pipeline/view_pipeline.h): viewer.js and three.js from
# the npm registry (package.json, package-lock.json; installed by `npm ci` into the build folder),
# bundled by esbuild into one script, embedded into the pipeline library as kViewerBundle so that
# the page the command writes opens from disk without network.
find_program(MARKERLESS_NPM npm)
if(NOT MARKERLESS_NPM)
  message(FATAL_ERROR "npm is needed to build the viewer's script (three.js): run "
                      "scripts/install_dependencies.sh (Debian packages nodejs, npm)")
endif()
set(viewer_source_dir "${PROJECT_SOURCE_DIR}/src/markerless/viewer")
set(npm_dir "${CMAKE_CURRENT_BINARY_DIR}/viewer_npm")
set(MARKERLESS_VIEWER_BUNDLE_CC "${CMAKE_CURRENT_BINARY_DIR}/viewer_bundle.cc")
set(sources package.json package-lock.json viewer.js)
list(TRANSFORM sources PREPEND "${viewer_source_dir}/")
add_custom_command(
  OUTPUT "${CMAKE_CURRENT_BINARY_DIR}/viewer_bundle.cc"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${npm_dir}"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different ${sources} "${npm_dir}"
  COMMAND "${MARKERLESS_NPM}" ci --silent --no-audit --no-fund --prefix "${npm_dir}"
  COMMAND "${npm_dir}/node_modules/.bin/esbuild" "${npm_dir}/viewer.js" --bundle --format=esm
          --minify --legal-comments=inline --log-level=warning "--outfile=${npm_dir}/viewer.bundle.js"
  COMMAND "${CMAKE_COMMAND}" "-DINPUT=${npm_dir}/viewer.bundle.js"
          "-DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/viewer_bundle.cc"
          -P "${viewer_source_dir}/EmbedViewerBundle.cmake"
  DEPENDS ${sources} "${viewer_source_dir}/EmbedViewerBundle.cmake"
  COMMENT "Bundling the viewer (three.js) with esbuild"
  VERBATIM)
