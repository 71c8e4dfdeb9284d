include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Where `cmake --install` puts the CMake package files (MarkerlessConfig.cmake, the targets).
set(MARKERLESS_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/Markerless")
# Headers of test and benchmark helpers that are never installed (the headers of TESTING
# libraries are left out as well, see markerless_add_library).
set(MARKERLESS_UNINSTALLED_HEADERS testing.h benchmark_main.h)

# markerless_add_library(NAME SOURCES ... [PUBLIC_LINK ...] [PRIVATE_LINK ...] [TESTING])
#   A static library markerless_<NAME>; headers are included as "markerless/<module>/<file>.h".
#   Unless TESTING (helpers for tests only), the library is installed with the headers of its
#   folder and exported as Markerless::<NAME> (markerless_install_package, at the end of the
#   top-level CMakeLists.txt, writes the package).
function(markerless_add_library name)
  cmake_parse_arguments(ARG "TESTING" "" "SOURCES;PUBLIC_LINK;PRIVATE_LINK" ${ARGN})
  set(target markerless_${name})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_include_directories(${target} PUBLIC
    "$<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>" "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_LINK} PRIVATE ${ARG_PRIVATE_LINK})
  set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE ON
    UNITY_BUILD ${MARKERLESS_UNITY_BUILD})
  if(ARG_TESTING)
    foreach(source IN LISTS ARG_SOURCES)
      get_filename_component(stem "${source}" NAME_WE)
      set_property(GLOBAL APPEND PROPERTY MARKERLESS_TESTING_HEADERS "${stem}.h")
    endforeach()
    return()
  endif()
  add_library(Markerless::${name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  set_property(GLOBAL APPEND PROPERTY MARKERLESS_INSTALLED_LIBRARIES ${target})
  set_property(GLOBAL APPEND PROPERTY MARKERLESS_INSTALLED_HEADER_DIRS "${CMAKE_CURRENT_SOURCE_DIR}")
endfunction()

# markerless_install_package(): installs every library registered by markerless_add_library,
# their headers, an INTERFACE target Markerless::markerless linking all of them, and the package
# files MarkerlessConfig.cmake / MarkerlessConfigVersion.cmake / MarkerlessTargets.cmake.
# MarkerlessConfig.cmake finds the third-party packages that the exported link interfaces name
# (static libraries carry their PRIVATE dependencies as $<LINK_ONLY:...>), collected here from
# the libraries' link lists, so a new module or dependency needs no change here.
function(markerless_install_package)
  get_property(libraries GLOBAL PROPERTY MARKERLESS_INSTALLED_LIBRARIES)
  get_property(header_dirs GLOBAL PROPERTY MARKERLESS_INSTALLED_HEADER_DIRS)
  get_property(testing_headers GLOBAL PROPERTY MARKERLESS_TESTING_HEADERS)
  list(REMOVE_DUPLICATES header_dirs)

  add_library(markerless_all INTERFACE)
  target_link_libraries(markerless_all INTERFACE ${libraries})
  set_target_properties(markerless_all PROPERTIES EXPORT_NAME markerless)
  add_library(Markerless::markerless ALIAS markerless_all)

  install(TARGETS ${libraries} markerless_all EXPORT MarkerlessTargets
    ARCHIVE DESTINATION "${CMAKE_INSTALL_LIBDIR}")
  set(exclude)
  foreach(header IN LISTS MARKERLESS_UNINSTALLED_HEADERS testing_headers)
    list(APPEND exclude PATTERN "${header}" EXCLUDE)
  endforeach()
  foreach(dir IN LISTS header_dirs)
    file(RELATIVE_PATH relative "${PROJECT_SOURCE_DIR}/src" "${dir}")  # markerless/<module>
    install(DIRECTORY "${dir}/" DESTINATION "${CMAKE_INSTALL_INCLUDEDIR}/${relative}"
      FILES_MATCHING PATTERN "*.h" ${exclude})
  endforeach()
  install(EXPORT MarkerlessTargets NAMESPACE Markerless:: DESTINATION "${MARKERLESS_INSTALL_CMAKEDIR}")

  # Third-party packages named in the link lists: `Namespace::target` -> find_dependency(Namespace
  # ${MARKERLESS_FIND_ARGS_<Namespace>}); opencv::<module> -> the imported target recreated.
  set(packages)
  set(opencv_modules)
  foreach(library IN LISTS libraries)
    get_target_property(link ${library} LINK_LIBRARIES)
    get_target_property(interface ${library} INTERFACE_LINK_LIBRARIES)
    string(REGEX MATCHALL "[A-Za-z0-9_]+::[A-Za-z0-9_]+" names "${link};${interface}")
    if(";${link};${interface};" MATCHES ";(\\$<LINK_ONLY:)?yaml-cpp>?;")
      list(APPEND packages yaml-cpp)
    endif()
    foreach(name IN LISTS names)
      if(name MATCHES "^opencv::(.+)$")
        list(APPEND opencv_modules ${CMAKE_MATCH_1})
      elseif(name MATCHES "^([A-Za-z0-9_]+)::" AND NOT CMAKE_MATCH_1 STREQUAL "Markerless")
        list(APPEND packages ${CMAKE_MATCH_1})
      endif()
    endforeach()
  endforeach()
  list(REMOVE_DUPLICATES packages)
  list(SORT packages)
  list(REMOVE_DUPLICATES opencv_modules)
  list(SORT opencv_modules)
  set(find_dependencies "")
  foreach(package IN LISTS packages)
    list(JOIN MARKERLESS_FIND_ARGS_${package} " " arguments)
    string(STRIP "${package} ${arguments}" arguments)
    string(APPEND find_dependencies "find_dependency(${arguments})\n")
  endforeach()
  set(MARKERLESS_FIND_DEPENDENCIES "${find_dependencies}")
  set(MARKERLESS_OPENCV_MODULES "${opencv_modules}")
  get_filename_component(MARKERLESS_OPENCV_LIBRARY_DIR "${OPENCV_core_LIBRARY}" DIRECTORY)
  set(MARKERLESS_INSTALLED_MODULES)
  foreach(library IN LISTS libraries)
    get_target_property(export_name ${library} EXPORT_NAME)
    list(APPEND MARKERLESS_INSTALLED_MODULES ${export_name})
  endforeach()

  set(config_dir "${PROJECT_BINARY_DIR}/cmake")
  configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/MarkerlessConfig.cmake.in"
    "${config_dir}/MarkerlessConfig.cmake"
    INSTALL_DESTINATION "${MARKERLESS_INSTALL_CMAKEDIR}"
    PATH_VARS CMAKE_INSTALL_INCLUDEDIR)
  write_basic_package_version_file("${config_dir}/MarkerlessConfigVersion.cmake"
    VERSION "${PROJECT_VERSION}" COMPATIBILITY SameMinorVersion)
  install(FILES "${config_dir}/MarkerlessConfig.cmake" "${config_dir}/MarkerlessConfigVersion.cmake"
    DESTINATION "${MARKERLESS_INSTALL_CMAKEDIR}")
endfunction()

# markerless_add_test(MODULE NAME SOURCES ... [LINK ...])
#   One test binary per file, registered in CTest as <MODULE>/<NAME> (e.g. body/skinning_test).
function(markerless_add_test module name)
  if(NOT MARKERLESS_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  set(target ${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LINK} markerless_testing GTest::gtest GTest::gmock GTest::gtest_main)
  add_test(NAME ${module}/${name} COMMAND ${target})
  set_tests_properties(${module}/${name} PROPERTIES
    ENVIRONMENT "MARKERLESS_DEFAULT_DATA_DIR=${MARKERLESS_DEFAULT_DATA_DIR}" TIMEOUT 600)
endfunction()

# markerless_add_benchmark(MODULE NAME SOURCES ... [LINK ...]): a Google Benchmark program.
function(markerless_add_benchmark module name)
  if(NOT MARKERLESS_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  set(target ${module}_${name})
  add_executable(${target} ${ARG_SOURCES})
  target_link_libraries(${target} PRIVATE ${ARG_LINK} markerless_testing benchmark::benchmark)
  target_compile_definitions(${target} PRIVATE
    MARKERLESS_DEFAULT_DATA_DIR="${MARKERLESS_DEFAULT_DATA_DIR}")
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/benchmarks")
endfunction()
