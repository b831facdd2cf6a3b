// Uses one public header of each installed module; exits 0 when they work.
#include <cstdio>

#include <linework/agents/message.hpp>
#include <linework/models/pose.hpp>

int main() {
  namespace lm = linework::models;
  const auto T = lm::fromRpy({0.1, 0.2, 0.3}, {0.0, 0.0, 0.5});
  const double err = (lm::compose(T, lm::inverse(T)).matrix() - Eigen::Matrix4d::Identity()).norm();
  const auto parsed =
      linework::agents::parseMessage("Man-machineInterface/TaskInstruction/InsertBolt");
  if (err > 1e-12 || !parsed.ok || parsed.message.fields.at(0) != "InsertBolt") {
    std::puts("consumer: FAILED");
    return 1;
  }
  std::puts("consumer: find_package(Linework) works");
  return 0;
}
