# File formats. Depends on body, camera and image only.
markerless_add_library(io
  SOURCES
    text_reader.cc
  PUBLIC_LINK markerless_body
  PRIVATE_LINK nlohmann_json::nlohmann_json)

markerless_add_test(io text_reader_test SOURCES text_reader_test.cc LINK markerless_io)
