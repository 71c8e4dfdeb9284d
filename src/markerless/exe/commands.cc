// The table of commands (`markerless --help` lists them in this order).
#include "markerless/exe/commands.h"

namespace markerless {

const std::vector<Command>& Commands() {
  static const std::vector<Command> kCommands = {
      {"demo", "Run the built-in demo on generated data (no external files needed)", RunDemo},
      {"convert", "Convert motions between ASF/AMC and BVH", RunConvert},
      {"info", "Summarise a skeleton, motion, mesh or body file (--json for machines)", RunInfo},
      {"body", "Build a body model (skeleton + skinned mesh + DOF layout) as one glTF file", RunBody},
      {"pose", "Write a body posed at frame k of a motion as OBJ and PNG", RunPose},
      {"import", "Make a capture from your own videos or image folders and a calibration file", RunImport},
      {"synth", "Write a synthetic multi-view capture with ground truth from a motion", RunSynth},
      {"segment", "Segment a capture into foreground masks (static Gaussian mixture); --eval", RunSegment},
      {"fit-body", "Estimate the subject's body (bone lengths, girth) from a capture's silhouettes", RunFitBody},
      {"track", "Track the body pose of a capture with the annealed particle filter", RunTrack},
      {"eval", "Evaluate a tracking result against ground-truth joints (summary, CSV, plots)", RunEval},
      {"export", "Export a tracking result as animated glTF, TRC (OpenSim) and C3D", RunExport},
      {"view", "Write a self-contained HTML page showing a tracking result in 3D", RunView},
      {"overlay", "Draw a tracking result and the ground truth on the images (PNGs, videos, contact sheet)", RunOverlay},
      {"experiment", "The paper's experiment: skin vs cylinder bodies on the CMU walks, several seeds", RunExperiment},
      {"version", "Print the version and the libraries it was built with", RunVersion},
  };
  return kCommands;
}

}  // namespace markerless
