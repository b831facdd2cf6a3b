// A quick look at calibration images before a whole set is detected: does any of the
// first few views show the target and, when none does, what do they show instead? So a
// wrong --board (chessboard:10x7 for a 9x6 board) is refused in seconds, naming the
// board that is there, instead of after detecting every image.
#pragma once

#include <string>
#include <vector>

#include <linework/calibration/targets.hpp>
#include <linework/models/hardware.hpp>

namespace linework::calibration {

/// What board-like pattern an 8-bit gray or RGB image shows, one phrase, by bounded work
/// independent of any target spec:
///  1. a chessboard of any size: one cv::findChessboardCornersSB call with
///     CALIB_CB_LARGER on a 3 x 3 pattern (the whole board the detector can grow from
///     it, its size read from the `meta` output; the larger count first)
///     -> "a chessboard of 9x6 inner corners";
///  2. otherwise tag36h11 tags (detectAprilTags with a 2-bit, then a 1-bit border)
///     -> "12 tag36h11 tags (ids 0..35, 2-bit border)";
///  3. otherwise dark blobs (cv::SimpleBlobDetector, default parameters), at least 6
///     -> "42 circle-like blobs";
///  4. else "nothing board-like".
/// Throws std::invalid_argument for an image that is not 1- or 3-channel 8-bit.
std::string describeBoardLikePattern(const models::Image& image);

/// The fail-early check of `linework calibrate mono|stereo`. Detects `target` (through
/// `cache`, so the detections are reused by the full pass) in the first
/// min(views, images.size()) of `images` (for stereo the left images: a pair needs
/// both), one image per hardware thread at a time, stopping after the first batch that
/// shows it. When none does, probes them (bounded:
/// the chessboard step of describeBoardLikePattern on each, keeping the largest board;
/// if none, describeBoardLikePattern on the first) and throws std::invalid_argument:
///   "no chessboard 10x7 inner corners, 40 mm squares (--board chessboard:10x7:0.04) in
///    the first 5 views (IMAGE0 … IMAGE4); the views show a chessboard of 9x6 inner
///    corners: check --board (COLSxROWS counts inner corners for a chessboard, tags for
///    an AprilGrid, circles for a circle grid)"
/// ("the first view (IMAGE0)" for one image; "nothing board-like" when the probe finds
/// nothing). Cost when it throws: `views` failed detections, in parallel (OpenCV's classic
/// chessboard detector takes ~0.3-3 s to fail on a 640 x 480 image, the more so the more the image
/// holds) plus ~0.1 s per probe. Throws as DetectionCache::detect for unreadable images
/// and std::invalid_argument for views < 1.
void requireTargetInFirstViews(const std::vector<std::string>& images, const TargetSpec& target,
                               DetectionCache& cache, const DetectOptions& options, int views = 5);

}  // namespace linework::calibration
