#include "markerless/pipeline/export_pipeline.h"

#include <algorithm>

#include <fmt/format.h>

#include "markerless/io/capture.h"
#include "markerless/util/error.h"
#include "markerless/util/file_util.h"
#include "markerless/util/require.h"

namespace markerless {

namespace fs = std::filesystem;

namespace {

std::optional<ExportFormat> FormatOfExtension(const fs::path& path) {
  const std::string extension = LowerExtension(path);
  if (extension == ".glb" || extension == ".gltf") return ExportFormat::kGltf;
  if (extension == ".trc") return ExportFormat::kTrc;
  if (extension == ".c3d") return ExportFormat::kC3d;
  return std::nullopt;
}

}  // namespace

ExportPipelineSummary RunExportPipeline(const ExportPipelineOptions& options) {
  MARKERLESS_REQUIRE(!options.result.empty(), "no result folder given");
  // Where the files go (checked before reading anything large).
  const std::optional<ExportFormat> out_format =
      options.out.empty() ? std::nullopt : FormatOfExtension(options.out);
  std::vector<std::pair<ExportFormat, fs::path>> targets;
  if (out_format) {
    MARKERLESS_REQUIRE(options.formats.size() <= 1,
                       "--out {} is one file; --format names {} formats (give a folder for several)",
                       options.out.string(), options.formats.size());
    MARKERLESS_REQUIRE(options.formats.empty() || options.formats[0] == *out_format,
                       "--out {} is a .{} file but --format says {}", options.out.string(),
                       ExportFormatName(*out_format), ExportFormatName(options.formats[0]));
    MARKERLESS_REQUIRE(!fs::is_directory(options.out), "--out {} is a folder, not a file",
                       options.out.string());
    targets.emplace_back(*out_format, options.out);
  } else {
    MARKERLESS_REQUIRE(options.out.empty() || options.out.extension().empty(),
                       "--out {}: '{}' is not an export extension (.glb, .gltf, .trc, .c3d); a "
                       "folder name has none",
                       options.out.string(), options.out.extension().string());
    MARKERLESS_REQUIRE(options.out.empty() || !fs::exists(options.out) || fs::is_directory(options.out),
                       "--out {} exists and is not a folder", options.out.string());
    std::vector<ExportFormat> formats = options.formats;
    if (formats.empty()) formats = {ExportFormat::kGltf, ExportFormat::kTrc, ExportFormat::kC3d};
    const fs::path dir = options.out.empty() ? options.result : options.out;
    for (ExportFormat format : formats) {
      if (std::none_of(targets.begin(), targets.end(),
                       [&](const auto& target) { return target.first == format; }))
        targets.emplace_back(format, dir / DefaultExportFileName(format));
    }
  }

  const TrackingResult result = ReadTrackingResult(options.result);
  const fs::path result_json = options.result / kTrackingResultFile;
  MARKERLESS_REQUIRE(result.info.frame_count > 0, "{} has no tracked frames to export",
                     result_json.string());

  ExportPipelineSummary summary;
  summary.frame_count = result.info.frame_count;
  if (options.world_up) {
    summary.world_up = *options.world_up;
    summary.world_up_source = "--world-up";
  } else if (result.info.world_up) {
    summary.world_up = *result.info.world_up;
    summary.world_up_source = result_json.string();
  } else {
    const fs::path manifest_path = result.info.capture / kCaptureManifestFile;
    try {
      summary.world_up = ReadCaptureManifest(manifest_path).world_up;
      summary.world_up_source = manifest_path.string();
    } catch (const Error& error) {
      MARKERLESS_THROW(InvalidInputError,
                       "the world's up direction is unknown: {} does not say it (written before "
                       "format_version 2), and the tracked capture's {} cannot be read ({}); give "
                       "--world-up y or z",
                       result_json.string(), manifest_path.string(), error.what());
    }
  }
  // Into the result folder, files must agree with its result.json.
  if (options.world_up && result.info.world_up &&
      (*options.world_up - *result.info.world_up).norm() > 1e-9) {
    for (const auto& [format, path] : targets)
      MARKERLESS_REQUIRE(
          fs::absolute(path).parent_path().lexically_normal() !=
              fs::absolute(options.result).lexically_normal(),
          "--world-up ({}, {}, {}) contradicts {}'s world_up ({}, {}, {}); give --out to write "
          "these exports elsewhere",
          options.world_up->x(), options.world_up->y(), options.world_up->z(),
          result_json.string(), result.info.world_up->x(), result.info.world_up->y(),
          result.info.world_up->z());
  }
  // Every file is written under a temporary name first and renamed when all are written, so a
  // format that refuses the result (e.g. C3D's 65535 frames) leaves none behind.
  // (The temporary folder keeps each file's own name, which TRC writes into its header.)
  std::vector<fs::path> temporaries;
  std::error_code ignored;
  try {
    for (const auto& [format, path] : targets) {
      const fs::path folder = path.parent_path() / ".markerless-export.partial";
      fs::create_directories(folder);
      temporaries.push_back(folder / path.filename());
      WriteResultExport(temporaries.back(), format, result, summary.world_up);
    }
    for (std::size_t i = 0; i < targets.size(); ++i) {
      fs::rename(temporaries[i], targets[i].second);
      summary.files.push_back(targets[i].second);
    }
  } catch (...) {
    for (const fs::path& temporary : temporaries) fs::remove(temporary, ignored);
    for (const fs::path& temporary : temporaries) fs::remove(temporary.parent_path(), ignored);
    throw;
  }
  for (const fs::path& temporary : temporaries) fs::remove(temporary.parent_path(), ignored);
  return summary;
}

}  // namespace markerless
