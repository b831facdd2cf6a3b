// system.yaml (system/config/system.yaml documents every key).
#include <yaml-cpp/yaml.h>

#include <fstream>
#include <set>
#include <sstream>

#include <linework/models/errors.hpp>
#include <linework/system/system.hpp>

namespace linework::system {

namespace {

models::SourceLocation at(const std::string& file, const YAML::Node& n) {
  const YAML::Mark m = n.Mark();
  return {file, m.line + 1, m.column + 1};
}

void checkKeys(const std::string& file, const YAML::Node& map, const std::set<std::string>& keys,
               const std::string& section) {
  if (!map.IsMap()) throw models::ParseError(at(file, map), section + " must be a map");
  for (const auto& kv : map) {
    const std::string k = kv.first.as<std::string>();
    if (!keys.count(k)) {
      std::string list;
      for (const auto& x : keys) list += (list.empty() ? "" : ", ") + x;
      throw models::ParseError(at(file, kv.first),
                               "unknown key '" + k + "' in " + section + " (keys: " + list + ")");
    }
  }
}

template <typename T>
T get(const std::string& file, const YAML::Node& n, const std::string& what) {
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    throw models::ParseError(at(file, n), what + ": expected " +
                                              (std::is_same_v<T, std::string> ? "text"
                                               : std::is_same_v<T, bool>      ? "true or false"
                                                                              : "a number"));
  }
}

}  // namespace

SystemConfig SystemConfig::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw models::ParseError({path, 0, 0}, "cannot open the system configuration");
  std::stringstream text;
  text << in.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::ParserException& e) {
    throw models::ParseError({path, e.mark.line + 1, e.mark.column + 1}, e.msg);
  }
  SystemConfig c;
  checkKeys(path, root,
            {"format", "version", "description", "robot", "scene", "task_db", "plugins", "bus",
             "hardware", "bolt_features", "simulation", "out", "pictures", "startup_wait_s"},
            "the system configuration");
  if (!root["format"] || get<std::string>(path, root["format"], "format") != "linework-system")
    throw models::ParseError(at(path, root), "format: expected 'linework-system'");
  if (!root["version"] || get<int>(path, root["version"], "version") != 1)
    throw models::ParseError(at(path, root), "version: expected 1");
  if (root["robot"]) c.robot_file = get<std::string>(path, root["robot"], "robot");
  if (root["scene"]) c.scene_file = get<std::string>(path, root["scene"], "scene");
  if (root["task_db"]) c.task_db = get<std::string>(path, root["task_db"], "task_db");
  if (root["plugins"]) {
    for (const auto& p : root["plugins"]) c.plugins.push_back(get<std::string>(path, p, "plugins"));
  }
  if (root["hardware"]) {
    c.hardware = get<std::string>(path, root["hardware"], "hardware");
    if (c.hardware != "sim" && (c.hardware.rfind("replay:", 0) != 0 || c.hardware.size() == 7))
      throw models::ParseError(at(path, root["hardware"]),
                               "hardware: '" + c.hardware + "' is not sim or replay:DIR");
  }
  if (root["bolt_features"]) {
    c.bolt_features = get<std::string>(path, root["bolt_features"], "bolt_features");
    if (c.bolt_features != "hardware" && c.bolt_features != "images")
      throw models::ParseError(
          at(path, root["bolt_features"]),
          "bolt_features: '" + c.bolt_features + "' is not hardware or images");
  }
  if (root["out"]) c.out_dir = get<std::string>(path, root["out"], "out");
  if (root["pictures"]) c.pictures = get<bool>(path, root["pictures"], "pictures");
  if (root["startup_wait_s"]) {
    c.startup_wait_s = get<double>(path, root["startup_wait_s"], "startup_wait_s");
    if (!(c.startup_wait_s >= 0))
      throw models::ParseError(at(path, root["startup_wait_s"]), "startup_wait_s must be >= 0");
  }
  if (const YAML::Node bus = root["bus"]) {
    checkKeys(path, bus,
              {"transport", "host", "first_port", "endpoints", "heartbeat_period_s",
               "heartbeat_misses", "curve"},
              "bus");
    const std::string transport =
        bus["transport"] ? get<std::string>(path, bus["transport"], "bus.transport") : "tcp";
    if (transport == "inproc") {
      c.endpoints = agents::BusEndpoints{};
    } else if (transport == "tcp") {
      const int port =
          bus["first_port"] ? get<int>(path, bus["first_port"], "bus.first_port") : 47810;
      if (port < 1024 || port > 65533)
        throw models::ParseError(
            at(path, bus["first_port"]),
            "bus.first_port: " + std::to_string(port) +
                " is outside [1024, 65533] (three consecutive ports are used)");
      const std::string host =
          bus["host"] ? get<std::string>(path, bus["host"], "bus.host") : "127.0.0.1";
      c.endpoints.commands = "tcp://" + host + ":" + std::to_string(port);
      c.endpoints.state_in = "tcp://" + host + ":" + std::to_string(port + 1);
      c.endpoints.state_out = "tcp://" + host + ":" + std::to_string(port + 2);
    } else {
      throw models::ParseError(at(path, bus["transport"]),
                               "bus.transport: '" + transport + "' is not tcp or inproc");
    }
    if (const YAML::Node e = bus["endpoints"]) {
      checkKeys(path, e, {"commands", "state_in", "state_out"}, "bus.endpoints");
      if (e["commands"]) c.endpoints.commands = get<std::string>(path, e["commands"], "commands");
      if (e["state_in"]) c.endpoints.state_in = get<std::string>(path, e["state_in"], "state_in");
      if (e["state_out"])
        c.endpoints.state_out = get<std::string>(path, e["state_out"], "state_out");
    }
    if (bus["heartbeat_period_s"]) {
      c.heartbeat_period_s = get<double>(path, bus["heartbeat_period_s"], "bus.heartbeat_period_s");
      if (!(c.heartbeat_period_s > 0 && c.heartbeat_period_s <= 10))
        throw models::ParseError(at(path, bus["heartbeat_period_s"]),
                                 "bus.heartbeat_period_s must be in (0, 10]");
    }
    if (bus["heartbeat_misses"]) {
      c.heartbeat_misses = get<int>(path, bus["heartbeat_misses"], "bus.heartbeat_misses");
      if (c.heartbeat_misses < 1)
        throw models::ParseError(at(path, bus["heartbeat_misses"]),
                                 "bus.heartbeat_misses must be >= 1");
    }
    if (const YAML::Node k = bus["curve"]) {
      checkKeys(
          path, k,
          {"server_public_key", "server_secret_key", "client_public_key", "client_secret_key"},
          "bus.curve");
      const auto key = [&](const char* name, std::string& into) {
        if (!k[name]) return;
        into = get<std::string>(path, k[name], std::string("bus.curve.") + name);
        if (into.size() != 40)
          throw models::ParseError(at(path, k[name]), std::string("bus.curve.") + name +
                                                          ": a Z85 key has 40 characters, got " +
                                                          std::to_string(into.size()));
      };
      key("server_public_key", c.security.server_public_key);
      key("server_secret_key", c.security.server_secret_key);
      key("client_public_key", c.security.client_public_key);
      key("client_secret_key", c.security.client_secret_key);
    }
  } else {
    c.endpoints = agents::BusEndpoints::loopback(47810);
  }
  if (const YAML::Node s = root["simulation"]) {
    checkKeys(path, s, {"perturbation", "seed", "realtime"}, "simulation");
    if (s["perturbation"])
      c.perturbation_file = get<std::string>(path, s["perturbation"], "simulation.perturbation");
    if (s["seed"]) c.seed = get<std::uint64_t>(path, s["seed"], "simulation.seed");
    if (s["realtime"]) c.realtime = get<bool>(path, s["realtime"], "simulation.realtime");
  }
  return c;
}

}  // namespace linework::system
