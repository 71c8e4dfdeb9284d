// Calibration files: reading and writing a Rig (camera/rig.h) in the formats of common tools.
//
// Every format stores per camera: a name, the image size [pixels], K = [fx 0 cx; 0 fy cy; 0 0 1]
// [pixels, OpenCV pixel-centre convention as camera/camera.h], OpenCV distortion (k1 k2 p1 p2
// [k3]) and the world -> camera pose x_cam = R x_world + t with t in METRES. Readers check every
// value (finite numbers, matrix shapes, K without skew, R a rotation, distortion models that
// Markerless can represent, unique names; a stored rotation matrix must satisfy
// |R^T R - I| <= 1e-4 and det R > 0 and is replaced by the nearest rotation, so printed
// rounding is tolerated) and throw ParseError whose message names the file,
// the camera and the key (and the line, for the formats with lines). A missing file is an
// IoError. Writers go through WriteFileAtomically (no partial files) and print doubles so that
// reading back gives the same values (17 significant digits or shortest round-trip form).
//
// kOpenCv: OpenCV FileStorage, YAML (.yml/.yaml) or JSON (.json; chosen by extension):
//   %YAML:1.0
//   ---
//   format: markerless-calibration     (optional on read)
//   cameras:
//      - name: cam1
//        image_width: 640
//        image_height: 480
//        K: !!opencv-matrix {rows: 3, cols: 3, dt: d, data: [fx, 0, cx, 0, fy, cy, 0, 0, 1]}
//        distortion: !!opencv-matrix {rows: 1, cols: 5, data: [k1, k2, p1, p2, k3]}
//        R: !!opencv-matrix {rows: 3, cols: 3, data: [...]}   cam_from_world rotation, row-major
//        t: !!opencv-matrix {rows: 3, cols: 1, data: [...]}   cam_from_world translation [m]
//   Readers also take `rvec` (3 values, Rodrigues rotation vector = axis * angle of R) instead of
//   R (both present: they must agree to 1e-6 rad), distortion of 4 values (k3 = 0) or OpenCV's
//   8/12/14 (the extra rational/thin-prism/tilt terms must be zero: Markerless models k1 k2 p1
//   p2 k3 only), and any matrix as an opencv-matrix or a plain (nested) sequence of numbers, in
//   rows x cols or its transpose for vectors. Unknown keys are ignored. The writer writes R.
// kToml: Pose2Sim / anipose TOML, one [table] per camera in file order (tables named
//   "metadata" are skipped): name = "cam_01" (default: the table name), size = [w, h],
//   matrix = K (3 rows), distortions = [k1, k2, p1, p2] (or 5 values with k3),
//   rotation = Rodrigues vector of R, translation = t [m], fisheye = false (true is rejected:
//   Markerless has no fisheye model). The writer writes 4 distortions when k3 = 0, else 5.
// kQualisys: a Qualisys QTM .qca.txt XML export, read only (no writer). Per <camera> (serial =
//   name; cameras with a model attribute that names neither "video" nor "none" are marker-only
//   and skipped, and cameras are sorted by serial in natural order, as Pose2Sim does):
//     width = fov_video right - left + 1, height = bottom - top + 1,
//     fx = focalLengthU / 64, fy = focalLengthV / 64 (QTM stores 1/64 pixel sub-units),
//     cx = centerPointU / 64 - left, cy = centerPointV / 64 - top,
//     k1 k2 k3 = radialDistortion1..3, p1 p2 = tangentalDistortion1..2 (as stored),
//     M = [r11 r12 r13; r21 r22 r23; r31 r32 r33] of <transform>, C = (x, y, z) [mm],
//     R = diag(1, -1, -1) M, t = -R C / 1000.
//   (QTM's camera looks along -Z with y up; diag(1, -1, -1) turns that into OpenCV's frame.)
//   NOTE: Pose2Sim's converter divides the distortion coefficients by 64 as well (a quirk: they
//   are unitless), so a Pose2Sim TOML made from a .qca.txt has distortions 64x smaller than the
//   rig read here; K, R, t and size agree. A viewrotation other than 0 is rejected.
// kEasyMocap: EasyMocap's intri.yml + extri.yml (OpenCV FileStorage YAML) in one folder:
//   intri.yml: names: ["1", "2", ...], K_<name> (3x3), dist_<name> (1x5; D_<name> also read),
//              H_<name>, W_<name> (image size; EasyMocap writes them only when it knows them, and
//              a missing one is an error here: add "H_<name>: <height>" and "W_<name>: <width>").
//   extri.yml: names, R_<name> (3x1 Rodrigues vector), Rot_<name> (3x3), T_<name> (3x1, metres).
//   The reader takes R_ like EasyMocap (a 3x3 R_ is read as a matrix) and falls back to Rot_;
//   both present: they must agree to 1e-4 rad (EasyMocap prints 6 decimals). A missing dist
//   reads as zero, as in EasyMocap. Names must be FileStorage keys ([A-Za-z0-9_-]).
#pragma once

#include <filesystem>
#include <string_view>

#include "markerless/camera/rig.h"

namespace markerless {

enum class CalibrationFormat { kAuto, kOpenCv, kToml, kQualisys, kEasyMocap };

// kAuto from the path: *.toml -> kToml; *.qca.txt / *.qca -> kQualisys; a directory, or a file
// named intri.yml / extri.yml -> kEasyMocap (both files in that folder);
// *.yml / *.yaml / *.json -> kOpenCv. For writing, also a path whose name has no extension (or
// ends in '/') -> kEasyMocap. Anything else: InvalidInputError naming the path.
CalibrationFormat DetectCalibrationFormat(const std::filesystem::path& path, bool for_writing);

// Reads a rig and validates it (Rig::Validate): ParseError naming file, camera and key.
Rig ReadCalibration(const std::filesystem::path& path,
                    CalibrationFormat format = CalibrationFormat::kAuto);

// Writes `rig` (validated first: InvalidInputError). Atomic (util/file_util.h). kOpenCv writes
// YAML, or JSON for a .json path. kEasyMocap: `path` is the folder (created when absent; a path
// to intri.yml / extri.yml means its folder) and receives intri.yml and extri.yml, each atomic.
// kQualisys is not writable (InvalidInputError).
void WriteCalibration(const std::filesystem::path& path, const Rig& rig,
                      CalibrationFormat format = CalibrationFormat::kAuto);

// "auto", "opencv", "toml", "qualisys", "easymocap" (InvalidInputError listing them otherwise).
CalibrationFormat ParseCalibrationFormat(std::string_view name);
std::string_view CalibrationFormatName(CalibrationFormat format);

}  // namespace markerless
