// C3D 3D-point files (the biomechanics exchange format, c3d.org "The C3D File Format User Guide"):
// written in the floating-point format on an Intel (little-endian) layout, read in any of the
// specification's layouts.
//
// Layout written (512-byte blocks; "word" = 16-bit integer, words counted from 1 as the
// specification does; every integer and float little-endian):
//   block 1          header: word 1 = parameter block 2 (byte 1) and key 0x50 (byte 2); word 2 =
//                    points; word 3 = analog samples per frame (0); words 4, 5 = first and last
//                    frame number; word 6 = max interpolation gap (0); words 7-8 = POINT:SCALE
//                    (float, negative: floating-point data); word 9 = POINT:DATA_START; word 10 =
//                    analog samples per point frame (0); words 11-12 = POINT:RATE (float);
//                    word 150 = 0x3039 (four-character event labels), word 151 = 0 events.
//   blocks 2..       parameters: bytes 0x01, 0x50, block count, processor 84 (Intel); then group
//                    and parameter records (name length, id, name, signed 16-bit offset to the next
//                    record counted from the offset itself, [type, dimensions, data], description
//                    length, description); the last record's offset is 0.
//     POINT          USED, FRAMES (int16), DATA_START (int16), SCALE, RATE (float), UNITS,
//                    LABELS, DESCRIPTIONS, X_SCREEN, Y_SCREEN (character arrays, space-padded)
//     ANALOG         USED = 0, RATE = the point rate, GEN_SCALE = 1
//     TRIAL          ACTUAL_START_FIELD, ACTUAL_END_FIELD (frame numbers as two int16 words,
//                    low word first; exact, where header words 4 and 5 clamp at 65535)
//     MANUFACTURER   COMPANY, SOFTWARE
//   block DATA_START per frame, per point: X, Y, Z (float, in POINT:UNITS) and the residual word
//                    as a float: 0 for a computed point (C3D: "processed, not a measured value"),
//                    -1 for a missing one (its X, Y, Z written as 0).
// POINT:SCALE is -(largest |coordinate| / 32000), as the specification asks even of float files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "markerless/io/trc.h"

namespace markerless {

struct C3dWriteOptions {
  std::string units = "mm";      // POINT:UNITS: "mm" or "m"
  int first_frame_number = 1;    // header word 4
  std::string x_screen = "+X";   // POINT:X_SCREEN / Y_SCREEN: the axes a viewer shows to the
  std::string y_screen = "+Z";   // right and upwards (+Z: the usual Z-up laboratory frame)
  std::string description;       // POINT:DESCRIPTIONS, one text for every point ("" = none)
};

// Writes `trajectories` (metres, MarkerTrajectories of io/trc.h; NaN = missing) atomically.
// InvalidInputError (before writing) for no points or more than 255 (one LABELS array), no frames
// or more than 65535, a rate <= 0, empty or non-ASCII labels, a frame with the wrong point count,
// an infinite coordinate, screens other than [+-][XYZ], or units other than mm and m.
void WriteC3d(const std::filesystem::path& path, const MarkerTrajectories& trajectories,
              const C3dWriteOptions& options = {});

// What ReadC3d found besides the points.
struct C3dFileInfo {
  int processor = 0;           // 84 Intel, 85 DEC, 86 MIPS (SGI/big-endian)
  bool float_data = false;     // POINT:SCALE < 0
  double scale = 0;            // POINT:SCALE
  int first_frame_number = 0;  // header word 4
  std::string x_screen, y_screen;  // POINT:X_SCREEN / Y_SCREEN ("" when absent)
};

// Reads the 3D points of any C3D file (Intel, DEC or MIPS layout; integer or float data; analog
// samples skipped): positions converted from POINT:UNITS (mm, cm, m) to metres, a point with a
// negative residual as NaN, times k / rate. IoError when unreadable; ParseError naming the file
// and what is wrong (bad key, processor type, truncated parameter or data section, missing
// POINT:USED / RATE / LABELS, unknown units).
MarkerTrajectories ReadC3d(const std::filesystem::path& path, C3dFileInfo* info = nullptr);
// The same from bytes in memory; `path` is only used in messages.
MarkerTrajectories ParseC3d(const std::string& bytes, const std::string& path,
                            C3dFileInfo* info = nullptr);

}  // namespace markerless
