# Segmentation: static Gaussian-mixture background model and mask clean-up. OpenCV (imgproc:
# morphology, connected components) only inside .cc files.
markerless_add_library(segment
  SOURCES background_model.cc mask_cleanup.cc mask_metrics.cc capture_segmenter.cc
  PUBLIC_LINK markerless_io markerless_image markerless_util
  PRIVATE_LINK opencv::imgproc opencv::core spdlog::spdlog)

markerless_add_test(segment background_model_test SOURCES background_model_test.cc LINK markerless_segment)
markerless_add_test(segment mask_cleanup_test SOURCES mask_cleanup_test.cc LINK markerless_segment)

markerless_add_benchmark(segment segment_benchmark SOURCES segment_benchmark.cc
  LINK markerless_segment opencv::video opencv::core opencv::imgproc)

# Quality table on synthetic captures (vs MOG2): a plain program in build/benchmarks (it links the
# synth module, which comes after segment, only for generating its inputs).
markerless_add_benchmark(segment segment_quality_bench SOURCES segment_quality_bench.cc
  LINK markerless_segment markerless_synth markerless_body opencv::video opencv::core spdlog::spdlog)

# Capture-level tests synthesise their inputs (synth comes after segment: test-only link).
markerless_add_test(segment capture_segmenter_test SOURCES capture_segmenter_test.cc
  LINK markerless_segment markerless_synth_testing)
