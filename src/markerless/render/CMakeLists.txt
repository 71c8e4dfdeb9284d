# Rendering: a triangle rasteriser and shaded mesh pictures for people to look at.
markerless_add_library(render
  SOURCES mesh_painter.cc silhouette.cc
  PUBLIC_LINK markerless_camera markerless_image markerless_body)

markerless_add_test(render triangle_rasterizer_test SOURCES triangle_rasterizer_test.cc LINK markerless_render)
markerless_add_test(render mesh_painter_test SOURCES mesh_painter_test.cc LINK markerless_render markerless_image)
markerless_add_test(render silhouette_test SOURCES silhouette_test.cc LINK markerless_render markerless_io)
markerless_add_benchmark(render silhouette_benchmark SOURCES silhouette_benchmark.cc LINK markerless_render markerless_io)
markerless_add_benchmark(render mesh_painter_benchmark SOURCES mesh_painter_benchmark.cc LINK markerless_render)
