// The subject's body from a capture's silhouettes (`markerless fit-body CAPTURE --out
// subject.glb`, and inline by `track --body auto`): a template body (a skeleton spec — the
// built-in humanoid, an ASF or a BVH — with a skin spec, io/body_source.h) re-proportioned by
// FitBody (track/body_fit.h) to frames the fit picks itself: `frames` frames spread over the
// first `span_s` seconds of the range.
//
// fit-body writes OUT (a body file, io/body_file.h, that `track --body` takes) and beside it
// OUT's stem + ".json": the factors, the measurements of the fitted and template skeletons
// (body/body_proportions.h, metres), the fit frames and energies, timings and provenance. It reads
// nothing of the capture's ground truth (the capture is opened without it) and never masks
// truth. Warnings name the camera and frames where a silhouette touches the image border (the
// person partly outside the view: its proportions are less certain there).
#pragma once

#include <filesystem>
#include <string>

#include "markerless/body/body_model.h"
#include "markerless/body/tracking_layout.h"
#include "markerless/io/body_source.h"
#include "markerless/io/capture.h"
#include "markerless/pipeline/mask_source.h"
#include "markerless/segment/capture_segmenter.h"
#include "markerless/track/body_fit.h"
#include "markerless/track/energy.h"
#include "markerless/track/observation.h"
#include "markerless/track/tracker.h"

namespace markerless {

// What fit-body and track --body auto share.
struct BodyFitSettings {
  std::string skeleton = "humanoid";   // template skeleton spec: humanoid | S.asf | M.bvh
  std::string skin = "procedural";     // skin spec: procedural | cylinders | makehuman[:PROXY] | FILE
  std::filesystem::path joint_map;     // a rigged FILE skin's joint map ("" = by name)
  double span_s = 1.0;                 // the fit frames spread over this many seconds (> 0)
  BodyFitOptions fit;                  // frames, steps, sweeps, factor ranges, the first pose search

  bool Check(std::string* why = nullptr) const;
};

// The template: `skin` built on `skeleton` with the tracking layout of source.layout (and the
// settings' joint map for a rigged skin).
BodyModel BuildTemplateBody(const BodyFitSettings& settings, const BodySourceOptions& source);

// FitBody on capture frames first..last with the masks of `masks` at the tracking resolution of
// `observation` (settings.span_s converted with the capture's frame rate). Warns, naming camera
// and frames, where a silhouette touches the image border.
BodyFitReport FitBodyToCapture(const Capture& capture, MaskSource* masks,
                               const BodyModel& template_body, int first_frame, int last_frame,
                               const BodyFitSettings& settings, const AnnealingOptions& annealing,
                               const EnergyOptions& energy, const ObservationOptions& observation);

// A table of what was estimated: stature and each segment [mm] of the fitted and the template
// skeleton, with the factors.
std::string DescribeBodyFit(const BodyFitReport& report, const BodyModel& template_body);

struct BodyFitPipelineOptions {
  std::filesystem::path capture;       // the capture folder
  std::filesystem::path out;           // the body file (.glb or .gltf)
  bool overwrite = false;              // replace an existing body file (and its .json)
  BodyFitSettings settings;
  std::filesystem::path makehuman_dir; // MakeHuman assets ("" = <shared data>/makehuman)
  TrackingLayoutOptions layout{.spine = true};  // stored in the body (as track's default)
  std::string masks = "auto";          // auto | capture | segment (never truth)
  std::string frames;                  // capture frames to fit on ("" all; the first 1 s used)
  AnnealingOptions annealing;          // the pose filter (seed, threads, particles, layers)
  InitialStddevOptions sigma;          // P_0 when annealing.initial_stddev is empty
  EnergyOptions energy;
  ObservationOptions observation;      // tracking resolution
  CaptureSegmenterOptions segmenter;   // masks segmented on the fly (threads = annealing's)
  std::string command_line;            // recorded in the report's provenance

  bool Check(std::string* why = nullptr) const;
};

struct BodyFitPipelineSummary {
  BodyFitReport report;
  std::string table;                   // DescribeBodyFit
  std::filesystem::path body_file, report_file;
  std::string masks;                   // the mask source used

  std::string ToString() const;
};

// See the file comment. InvalidInputError for bad options, an existing OUT without overwrite, an
// extension other than .glb/.gltf, --masks truth, and as FitBody (fewer than 2 usable views in
// the first frame, ...). Nothing is written unless the fit completes.
BodyFitPipelineSummary RunBodyFitPipeline(const BodyFitPipelineOptions& options);

}  // namespace markerless
