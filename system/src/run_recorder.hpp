// The recording of a run (system.hpp, "Recording"): the VisionSystem's Find frames into a
// Linework dataset with Find's estimates, and the MoveVF measurements into
// DIR/movevf/points.csv. What the controller measured comes from the agents; the truth of
// a frame, when the hardware has one (the simulation), from its RecordingTruth, which the
// controller never reads. Thread-safe: the VisionSystem and the ArmController record.
#pragma once

#include <fstream>
#include <memory>
#include <mutex>
#include <string>

#include <linework/models/hardware/hardware_set.hpp>
#include <linework/models/robot.hpp>
#include <linework/system/hardware_instance.hpp>
#include <linework/system/system.hpp>
#include <linework/vision/find.hpp>

namespace linework::datasets {
class Recorder;
}

namespace linework::system {

class RunRecorder {
 public:
  /// Creates the dataset in record.dir. Throws std::runtime_error when it cannot.
  RunRecorder(const SystemConfig::Record& record, const models::RobotModel& robot,
              RecordingTruth* truth);
  ~RunRecorder();

  /// One Find frame with its estimate and the believed robot state.
  void recordFind(const models::StereoFrame& frame, const std::string& hole,
                  const vision::FindResult& result, const models::RobotModel& believed);
  /// The next MoveVF's samples are move = previous + 1.
  void beginMoveVF();
  /// One MoveVF measurement at robot time t_s.
  void recordMoveVF(double t_s, models::DeviceStatus status, const models::BoltImagePoints& p,
                    const std::string& tip, const std::string& hole);
  /// Writes dataset.yaml; idempotent.
  void close();
  RecordingInfo info() const;

 private:
  mutable std::mutex mutex_;
  std::unique_ptr<datasets::Recorder> recorder_;
  RecordingTruth* truth_;
  std::string camera_, tcp_, tip_;
  RecordingInfo info_;
  double last_stamp_s_ = -1.0;
  std::ofstream movevf_log_;
  int movevf_moves_ = 0;
};

/// A bolt feature source that records every measurement (RunRecorder::recordMoveVF).
class RecordedFeatures final : public models::ServoFeatureSource {
 public:
  RecordedFeatures(models::ServoFeatureSource& source, models::Clock& clock, RunRecorder& recorder,
                   std::string tip, std::string hole);
  double tailOffset_m() const override { return source_.tailOffset_m(); }
  models::DeviceStatus start() override { return source_.start(); }
  models::DeviceStatus measure(models::BoltImagePoints& points) override;
  std::string sourceName() const override { return source_.sourceName(); }
  std::string lastError() const override { return source_.lastError(); }

 private:
  models::ServoFeatureSource& source_;
  models::Clock& clock_;
  RunRecorder& recorder_;
  std::string tip_, hole_;
};

}  // namespace linework::system
