# Rendering: a triangle rasteriser and shaded mesh pictures for people to look at.
markerless_add_library(render
  SOURCES mesh_painter.cc
  PUBLIC_LINK markerless_camera markerless_image markerless_body)

markerless_add_test(render triangle_rasterizer_test SOURCES triangle_rasterizer_test.cc LINK markerless_render)
markerless_add_test(render mesh_painter_test SOURCES mesh_painter_test.cc LINK markerless_render markerless_image)
