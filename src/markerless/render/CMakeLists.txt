# Rendering: a triangle rasteriser and shaded mesh pictures for people to look at.
markerless_add_library(render
  SOURCES mesh_painter.cc silhouette.cc
  PUBLIC_LINK markerless_camera markerless_image markerless_body)
# Never combined in a unity build (MARKERLESS_UNITY_BUILD, scripts/demo.sh): it defines short macros
# (splat, test) and is the hot path, compiled the same way in every build.
set_source_files_properties(silhouette.cc PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

markerless_add_test(render triangle_rasterizer_test SOURCES triangle_rasterizer_test.cc LINK markerless_render)
markerless_add_test(render mesh_painter_test SOURCES mesh_painter_test.cc LINK markerless_render markerless_image markerless_allocation_counter)
markerless_add_test(render silhouette_test SOURCES silhouette_test.cc LINK markerless_render markerless_io markerless_allocation_counter)
markerless_add_benchmark(render silhouette_benchmark SOURCES silhouette_benchmark.cc LINK markerless_render markerless_io)
markerless_add_benchmark(render mesh_painter_benchmark SOURCES mesh_painter_benchmark.cc LINK markerless_render)
