# Synthetic multi-view captures: backdrops, actor compositing, capture writing.
markerless_add_library(synth
  SOURCES
    backdrop.cc
    actor_renderer.cc
    capture_synthesizer.cc
  PUBLIC_LINK markerless_io markerless_render markerless_image markerless_camera
  PRIVATE_LINK opencv::imgproc nlohmann_json::nlohmann_json)

markerless_add_test(synth actor_renderer_test SOURCES actor_renderer_test.cc LINK markerless_synth)

markerless_add_test(synth backdrop_test SOURCES backdrop_test.cc LINK markerless_synth markerless_image)

markerless_add_test(synth capture_synthesizer_test SOURCES capture_synthesizer_test.cc LINK markerless_synth)

markerless_add_benchmark(synth synth_benchmark SOURCES synth_benchmark.cc LINK markerless_synth)

# Small synthetic captures shared by the tests of later modules (segment, track, eval, exe).
if(MARKERLESS_BUILD_TESTS)
  markerless_add_library(synth_testing
    SOURCES synth_testing.cc
    PUBLIC_LINK markerless_synth markerless_body markerless_camera markerless_util
    PRIVATE_LINK fmt::fmt
    TESTING)
endif()
