# Image and bit-mask types (no OpenCV in headers) and image file I/O.
markerless_add_library(image
  SOURCES bit_mask.cc image_io.cc video_io.cc
  PUBLIC_LINK markerless_util
  PRIVATE_LINK opencv::videoio opencv::imgcodecs opencv::imgproc opencv::core)

markerless_add_test(image image_test SOURCES image_test.cc LINK markerless_image)
markerless_add_test(image bit_mask_test SOURCES bit_mask_test.cc LINK markerless_image markerless_allocation_counter)
markerless_add_test(image image_io_test SOURCES image_io_test.cc LINK markerless_image)
markerless_add_test(image video_io_test SOURCES video_io_test.cc LINK markerless_image)
