// ROS 1 bags in and out of Linework datasets (datasets/FORMAT.md, "Importing"), through
// Debian's rosbag_storage: no roscore, no ROS node. (ROS 2 bags, MCAP, are not read.)
//
// Import (importRosbag): a stereo pair of image topics into a dataset.
//  - Images: sensor_msgs/Image with encoding mono8, rgb8, bgr8, rgba8 or bgra8 (8UC1 is
//    read as mono8; bgr/bgra become RGB, the alpha channel is dropped; row padding in
//    `step` is skipped), or sensor_msgs/CompressedImage (any format OpenCV decodes, e.g.
//    "jpeg", "png", "bgr8; jpeg compressed bgr8"; 8-bit gray or colour). Other encodings
//    (bayer_*, yuv422, 16-bit, ...) are refused with the encoding named. Both cameras
//    must give images of one size and kind.
//  - Pairing: by header stamp. Both topics are sorted by stamp and walked together; a
//    left and a right image pair when their stamps differ by at most max_skew_s and
//    neither has a nearer partner; every image is used at most once. Images without a
//    partner are counted (unpaired_left, unpaired_right) and skipped. The frame's stamp
//    is the left image's: stamp_s = (sec * 1e9 + nsec) * 1e-9, one double, so stamps
//    of ~1.7e9 s (Unix time) carry the double's rounding of ~1e-7 s (pairing and
//    interpolation are done in integer nanoseconds before that).
//  - Calibration (camera_info_topics): the FIRST sensor_msgs/CameraInfo of each camera
//    (later ones are not compared) into calibration/stereo.yaml
//    (calibration::writeStereoCalibration). Intrinsics are K and D: distortion_model
//    plumb_bob (D = k1 k2 p1 p2 k3, OpenCV's order; 4 values read with k3 = 0; an empty
//    or all-zero D of any model is no distortion) or rational_polynomial whose terms
//    after k3 are zero. K must have no skew; binning and ROI must be unset (0 or the
//    full image); the size must be the images' size. Extrinsics come from R and P, the
//    stereo rectification of the pair (ROS's and OpenCV's convention, as
//    camera_calibration and cv::stereoRectify write it): P_i = K'[I | t_i] with
//    t_i = (P_i(0,3) / P_i(0,0), P_i(1,3) / P_i(1,1), 0) (so the right camera's
//    P(0,3) = Tx = -fx' B for a baseline B along x'), R_i = R_rect_i_cam_i, and
//      T_left_right = R_l^T [I | t_l - t_r] R_r        (rotation R_l^T R_r).
//    Limits: this is exact only for a rectified pair's CameraInfo (the two rectified
//    frames parallel); it is only as accurate as the digits of P; P(2,3) must be 0 and
//    the baseline t_l - t_r must not be zero (a pair of mono CameraInfo, R = I and
//    P = [K | 0], is refused: no extrinsics in it).
//  - Ground truth (ground_truth: any number of topic + name): each topic is
//    geometry_msgs/PoseStamped or TransformStamped, read as T_world_<name> (world = the
//    messages' header.frame_id), interpolated at each frame stamp within that topic's
//    span (translation linear, rotation slerp: models::interpolate), like the EuRoC
//    importer; a frame outside a topic's span gets no pose of that name. Quaternions
//    must have norm 1 within 1e-3 (then normalised); two poses with one stamp on one
//    topic are refused. Names must be unique, non-empty and without ','.
//
// Export (exportRosbag): a dataset (and optionally a run folder of estimates) to a bag
// that RViz opens, written to BAG.tmp and renamed to BAG when complete. Topics (PREFIX =
// options.topic_prefix, default /linework):
//   PREFIX/left/image_raw, PREFIX/right/image_raw    sensor_msgs/Image, mono8 or rgb8,
//                                                     frame_id left_camera / right_camera
//   PREFIX/left/camera_info, PREFIX/right/camera_info sensor_msgs/CameraInfo per frame,
//                                                     plumb_bob, R1/P1 and R2/P2 of the
//                                                     calibration file (mono: R = I,
//                                                     P = [K | 0]); none without a camera
//   PREFIX/groundtruth/<name>                         geometry_msgs/PoseStamped T_world_name,
//                                                     frame_id world, for every pose name of
//                                                     the dataset
//   PREFIX/groundtruth_points/<name>                  geometry_msgs/PointStamped, world
//   PREFIX/estimates/<object>                         PoseStamped of the run's poses with
//                                                     status ok, frame_id = ref (left_camera
//                                                     or world)
//   PREFIX/estimates_points/<name>                    PointStamped of the ok points
// Every message's header stamp is the dataset frame's stamp_s (rounded to the nearest
// ns); the bag time is the same (at least 1 ns: rosbag refuses 0). Names that are not
// valid ROS names have their other characters replaced by '_'. Importing the export with
// --left-topic PREFIX/left/image_raw --right-topic PREFIX/right/image_raw
// --camera-info-topics PREFIX/left/camera_info,PREFIX/right/camera_info and, for each
// pose name N of the dataset, --gt-topic PREFIX/groundtruth/N --gt-frame N
// (rosbagTruthTopics gives that list) gives back the images, stamps (to 1 ns),
// calibration and every ground-truth pose (to ~1e-16: a quaternion round trip; the
// truth is re-interpolated at the stamps it was sampled at). Ground-truth points and
// estimates are written but not imported.
//
// Errors: models::ParseError located at the bag ("BAG: message") or the dataset/run
// file, std::invalid_argument for bad options. Texts (tests/datasets/rosbag_test.cpp):
//   BAG: not a ROS 1 bag (rosbag: Error reading version line)
//   BAG: the bag has no images (no sensor_msgs/Image or sensor_msgs/CompressedImage
//     topic); its topics: /imu (sensor_msgs/Imu, 10 messages)
//   BAG: --left-topic '/cam/left' is not in the bag; its topics: /a (sensor_msgs/Image,
//     3 messages), /b (...)
//   BAG: --gt-topic '/imu' is a sensor_msgs/Imu topic, expected geometry_msgs/PoseStamped
//     or geometry_msgs/TransformStamped
//   BAG: topic '/cam/left', frame 0 (stamp 100.5 s): encoding 'bayer_rggb8' is not
//     supported (mono8, rgb8, bgr8, rgba8, bgra8, 8UC1)
//   BAG: no left/right pairs within --max-skew 1e-04 s (6 images on /a, 6 on /b)
//   BAG: camera info '/l_info', '/r_info': no stereo baseline (P(0,3) and P(1,3) are the
//     same in both cameras; the CameraInfo of a rectified stereo pair is needed ...)
//     (calibration::rosStereoCalibration's texts, which does the R/P math)
//   BAG: topic '/l_info': distortion model 'equidistant' with 4 coefficients is not
//     supported (plumb_bob: k1 k2 p1 p2 k3)
//   ground-truth name 'CrossArm' is given twice (--gt-frame): one name per --gt-topic
//     (std::invalid_argument)
// Everything but the images is checked before anything is written.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <linework/datasets/import.hpp>

namespace linework::datasets {

/// A ground-truth topic of a bag and the pose name its poses are written as.
struct RosbagTruthTopic {
  std::string topic;  ///< geometry_msgs/PoseStamped or TransformStamped.
  std::string name;   ///< T_world_<name>: non-empty, no ',', unique among the topics.
};

struct RosbagImportOptions {
  std::string left_topic;        ///< Required: sensor_msgs/Image or CompressedImage.
  std::string right_topic;       ///< Required.
  std::string left_info_topic;   ///< sensor_msgs/CameraInfo; "" = no calibration (both
  std::string right_info_topic;  ///< or neither).
  std::vector<RosbagTruthTopic> ground_truth;  ///< Empty = no ground truth.
  double max_skew_s = 1e-3;  ///< Largest |stamp_left - stamp_right| of a pair, >= 0.
  bool gray = false;         ///< Convert colour images to gray.
  std::string name;          ///< "" = the output folder's name.
  std::string created_by;
  bool overwrite = false;
};

/// ImportSummary::truth_frames counts the frames with a pose of every ground-truth topic.
struct RosbagImportSummary : ImportSummary {
  std::int64_t unpaired_left = 0;   ///< Left images without a right partner (skipped).
  std::int64_t unpaired_right = 0;  ///< Right images without a left partner (skipped).
  std::int64_t truth_poses = 0;     ///< Ground-truth poses written, over all topics.
  std::int64_t truth_outside = 0;   ///< Frames outside the span of at least one topic.
};

/// The ground-truth topics of exportRosbag(dataset) under `topic_prefix`, one per pose
/// name of the dataset, in the order of first appearance: {PREFIX/groundtruth/N', N}
/// (N' = N with the characters that are not valid in a ROS name replaced by '_').
/// Throws models::ParseError from opening the dataset.
std::vector<RosbagTruthTopic> rosbagTruthTopics(const std::string& dataset_dir,
                                                const std::string& topic_prefix = "/linework");

/// Imports `bag` into the dataset folder `out_dir` (see the file comment). `skipped` is
/// unpaired_left + unpaired_right. Nothing is written before the topics, types, camera
/// info and ground truth have been checked; an image that fails later (encoding, size)
/// leaves an unfinished dataset (no dataset.yaml), as every importer does.
RosbagImportSummary importRosbag(const std::string& bag, const std::string& out_dir,
                                 const RosbagImportOptions& options);

struct RosbagExportOptions {
  std::string estimates_dir;               ///< Run folder (estimates.hpp); "" = none.
  std::string topic_prefix = "/linework";  ///< "/" + name segments, no trailing '/'.
  bool overwrite = false;                  ///< Replace an existing bag file.
};

struct RosbagExportSummary {
  std::int64_t frames = 0;
  std::int64_t truth_poses = 0;
  std::int64_t truth_points = 0;
  std::int64_t estimate_poses = 0;     ///< Written (status ok).
  std::int64_t estimate_points = 0;    ///< Written (status ok).
  std::int64_t estimates_skipped = 0;  ///< Poses and points whose status is not ok.
  std::string message;                 ///< One line for people.
};

/// Writes the dataset `dataset_dir` (and options.estimates_dir) to the bag `bag`. Throws
/// std::invalid_argument when `bag` exists and !options.overwrite, for a bad prefix, or
/// a negative frame stamp; models::ParseError from reading the dataset or the run folder,
/// and for an estimate at a frame the dataset does not have.
RosbagExportSummary exportRosbag(const std::string& dataset_dir, const std::string& bag,
                                 const RosbagExportOptions& options = {});

}  // namespace linework::datasets
