// Replay throughput: `linework replay --rate max` on the committed sample dataset
// (datasets/samples/default_sweep: 21 stereo frames 640x480 gray at 5 Hz, i.e. 4.2 s of
// data), tracking the crossarm (stereo, edge and edge+klt) with and without Find on every
// frame. Prints, per configuration, the frames/s and the real-time factor that replay
// measured (run.yaml: dataset time / wall time, > 1 = faster than real time), and from
// the CPU time of replay's frame loop (run.yaml cpu_time_s: what the figures are on an
// idle core when the machine is shared) the CPU ms/frame and the CPU real-time factor.
// Measured, never asserted.
//
//   build/<dir>/bench/datasets_replay_bench [DATASET]
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <linework/datasets/estimates.hpp>

namespace {

double loadAverage() {
  double load[1] = {0};
  return getloadavg(load, 1) == 1 ? load[0] : 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string src = LINEWORK_BENCH_SOURCE_DIR;
  const std::string dataset = argc > 1 ? argv[1] : src + "/datasets/samples/default_sweep";
  const auto tmp = std::filesystem::temp_directory_path() /
                   ("linework_replay_bench_" + std::to_string(::getpid()));
  struct Config {
    const char* name;
    std::string args;
  };
  const Config configs[] = {
      {"stereo edge", "--object CrossArm --features edge"},
      {"stereo edge+klt", "--object CrossArm --features edge,klt"},
      {"mono edge", "--object CrossArm --features edge --mono"},
      {"stereo edge + find every frame",
       "--object CrossArm --features edge --find Hole_RoadSide_CrossArm"},
  };
  std::printf("linework replay --rate max on %s\n", dataset.c_str());
  std::printf("%-32s %7s %9s %11s %13s %13s\n", "configuration", "frames", "frames/s", "x realtime",
              "cpu ms/frame", "cpu x realtime");
  for (const Config& c : configs) {
    const std::string out = (tmp / "run").string();
    const std::string cmd = std::string(LINEWORK_BENCH_EXE) + " replay " + dataset +
                            " --rate max --overwrite " + c.args + " --out " + out + " >/dev/null";
    if (std::system(cmd.c_str()) != 0) {
      std::printf("%-32s failed: %s\n", c.name, cmd.c_str());
      continue;
    }
    const auto est = linework::datasets::readEstimates(out, true);
    const double cpu = est.info.cpu_time_s;
    std::printf("%-32s %7lld %9.2f %11.2f %13.1f %13.2f\n", c.name,
                static_cast<long long>(est.info.frames), est.info.frames_per_s,
                est.info.realtime_factor, 1e3 * cpu / static_cast<double>(est.info.frames),
                cpu > 0 ? est.info.dataset_duration_s / cpu : 0.0);
  }
  std::printf("(per frame: PNG decoding of both images + tracking [+ Find]; load average %.1f)\n",
              loadAverage());
  std::filesystem::remove_all(tmp);
  return 0;
}
