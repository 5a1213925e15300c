#pragma once
// A scan's frames on disk, so that a failed calibration in the field can be sent in and
// decoded again with no devices: DIR/index.json and DIR/<camera>/<pattern>.png, the images
// exactly as the scan decoded them (averaged, 8-bit grey, lossless). The format is in
// docs/calibration.md ("Captures that replay").
//
// Also OpenCV's layout for its structured_light GrayCodePattern: one folder per camera with
// the pattern images in OpenCV's order, then the white and the black image (see
// read_opencv_gray_code_capture).

#include <filesystem>
#include <string>
#include <vector>

#include "touchshell/calib/patterns.h"
#include "touchshell/calib/scan_capture.h"

namespace touchshell::calib {

struct SavedScanCapture {
  std::string strategy;  // "circles" or "gray": which patterns were shown
  std::string projector_name;
  ImageSize projector;
  std::vector<std::string> cameras;  // names, in the board's order
  ScanCapture capture;
};

// Writes DIR (created if needed; an existing index.json is replaced last, so a folder is
// never left with an index naming images that were not written).
Status write_scan_capture(const std::filesystem::path& dir, const SavedScanCapture& saved, const std::vector<Pattern>& patterns);

// Reads a folder write_scan_capture wrote. Every error names the file and what is wrong: a
// missing image, one of the wrong size, an index that is not this format.
Result<SavedScanCapture> read_scan_capture(const std::filesystem::path& dir);

// The names OpenCV's GrayCodePattern gives its images, in its order: for each column bit
// from the most significant, the pattern and its inverse, then the same for the rows; then
// "white" and "black". Our own Gray-code patterns (gray_code_patterns) are in this order.
std::vector<std::string> opencv_gray_code_order(ImageSize projector);

// DIR/<camera>/ holding, sorted by file name, the 2*(ceil(log2 W) + ceil(log2 H)) pattern
// images in OpenCV's order and then the white and the black image, as OpenCV's
// structured_light samples capture them; cameras sorted by folder name. Gives a capture of
// strategy "gray" under our pattern names.
Result<SavedScanCapture> read_opencv_gray_code_capture(const std::filesystem::path& dir, ImageSize projector);

}  // namespace touchshell::calib
