// Message round trip on the bus: AgentLink::request() to an echo agent (command ->
// acknowledgement -> result, each through the broker), in process (inproc://) and over
// loopback TCP; and, as the anchor, a bare ZeroMQ REQ/REP round trip on loopback TCP in
// the same run. Run: build/release/bench/agents_bus_bench
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>
#include <zmq.hpp>

#include <linework/agents/agent.hpp>
#include <linework/agents/bus.hpp>

namespace la = linework::agents;
using namespace std::chrono_literals;

namespace {

void busRoundTrip(benchmark::State& state, bool tcp) {
  auto context = std::make_shared<la::BusContext>();
  la::BusEndpoints endpoints;
  if (tcp) endpoints = {"tcp://127.0.0.1:*", "tcp://127.0.0.1:*", "tcp://127.0.0.1:*"};
  la::Broker broker(context, endpoints);
  const auto bound = broker.endpoints();
  std::atomic<bool> stop = false;
  std::atomic<bool> ready = false;
  std::thread echo([&] {
    la::Agent agent(context, "ArmController", bound);
    agent.on("Echo", [](const la::Envelope& e) { return e.message; });
    ready = true;
    agent.run(stop, 1ms);
  });
  while (!ready) std::this_thread::sleep_for(1ms);
  la::AgentLink planner(context, "TaskPlanner", bound);
  const la::Message m{"TaskPlanner", "Echo", {"Hole_RoadSide_CrossArm", "0.000000", "41.198987"}};
  // Warm up the connection.
  for (int i = 0; i < 100; ++i) {
    if (planner.request("ArmController", m, 5s).status == la::RequestStatus::kOk) break;
  }
  std::int64_t failures = 0;
  for (auto _ : state) {
    const auto r = planner.request("ArmController", m, 5s);
    if (r.status != la::RequestStatus::kOk) ++failures;
  }
  state.counters["failures"] = static_cast<double>(failures);
  stop = true;
  echo.join();
}

void BM_BusRoundTripInproc(benchmark::State& state) { busRoundTrip(state, false); }
void BM_BusRoundTripLoopbackTcp(benchmark::State& state) { busRoundTrip(state, true); }

// Anchor: bare ZeroMQ REQ/REP over loopback TCP, one small message each way.
void BM_ZmqReqRepLoopbackTcp(benchmark::State& state) {
  zmq::context_t context(1);
  zmq::socket_t rep(context, zmq::socket_type::rep);
  rep.set(zmq::sockopt::linger, 0);
  rep.bind("tcp://127.0.0.1:*");
  const std::string endpoint = rep.get(zmq::sockopt::last_endpoint);
  std::atomic<bool> stop = false;
  std::thread server([&] {
    rep.set(zmq::sockopt::rcvtimeo, 50);
    while (!stop) {
      zmq::message_t request;
      if (!rep.recv(request)) continue;
      rep.send(request, zmq::send_flags::none);
    }
  });
  zmq::socket_t req(context, zmq::socket_type::req);
  req.set(zmq::sockopt::linger, 0);
  req.connect(endpoint);
  const std::string text = "TaskPlanner/Echo/Hole_RoadSide_CrossArm/0.000000/41.198987";
  for (auto _ : state) {
    req.send(zmq::buffer(text), zmq::send_flags::none);
    zmq::message_t reply;
    (void)req.recv(reply);
  }
  stop = true;
  server.join();
}

}  // namespace

BENCHMARK(BM_BusRoundTripInproc)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_BusRoundTripLoopbackTcp)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ZmqReqRepLoopbackTcp)->Unit(benchmark::kMicrosecond);
BENCHMARK_MAIN();
