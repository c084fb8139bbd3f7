// haptic-server: the real-time experiment server.
//
//   haptic-server [--config FILE] [--bind ADDR] [--port N] [--web-root DIR]
//                 [--token TOKEN] [--recording-dir DIR] [--max-experiments N]
//                 [--rt-workers N] [--no-realtime]
//
// Without --config, config/server.json is read if it exists. --port 0 picks a free
// port; the line "listening on http://ADDR:PORT/" on stdout says which. With the token
// "auto" (the default), a second line "dashboard: http://ADDR:PORT/?token=..." follows.
#include <spdlog/spdlog.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/signal_set.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "app.h"
#include "haptics/check.h"
#include "haptics/config.h"
#include "net.h"

namespace {

int Usage(const char* msg) {
  std::fprintf(stderr,
               "%s\nusage: haptic-server [--config FILE] [--bind ADDR] [--port N] [--web-root DIR] [--token TOKEN]\n"
               "                     [--recording-dir DIR] [--max-experiments N] [--rt-workers N] [--no-realtime]\n",
               msg);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using nlohmann::json;
  std::string config_path;
  json overrides = json::object();
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) throw std::runtime_error(std::string(name) + " needs a value");
      return argv[++i];
    };
    try {
      if (a == "--config") config_path = value("--config");
      else if (a == "--bind") overrides["bind"] = value("--bind");
      else if (a == "--port") overrides["port"] = std::stoi(value("--port"));
      else if (a == "--web-root") overrides["web_root"] = value("--web-root");
      else if (a == "--token") overrides["token"] = value("--token");
      else if (a == "--recording-dir") overrides["recording"]["dir"] = value("--recording-dir");
      else if (a == "--max-experiments") overrides["limits"]["max_experiments"] = std::stoi(value("--max-experiments"));
      else if (a == "--rt-workers") overrides["realtime"]["workers"] = std::stoi(value("--rt-workers"));
      else if (a == "--no-realtime") {
        overrides["realtime"]["sched_fifo"] = false;
        overrides["realtime"]["lock_memory"] = false;
      } else if (a == "--help" || a == "-h") {
        Usage("haptic-server: the real-time haptic experiment server");
        return 0;
      } else {
        return Usage(("unknown argument " + a).c_str());
      }
    } catch (const std::exception& e) {
      return Usage(e.what());
    }
  }

  haptics::server::ServerConfig config;
  try {
    json j = json::object();
    if (config_path.empty() && std::filesystem::exists("config/server.json")) config_path = "config/server.json";
    if (!config_path.empty()) {
      std::ifstream in(config_path);
      if (!in) throw haptics::ParamError("--config", "cannot read " + config_path);
      std::stringstream ss;
      ss << in.rdbuf();
      j = haptics::ParseJson(ss.str(), config_path);
    }
    j.merge_patch(overrides);
    config = haptics::server::LoadServerConfig(j);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "haptic-server: bad configuration: %s\n", e.what());
    return 2;
  }

  try {
    // The App outlives the io_context: sessions still queued in it at shutdown are
    // destroyed with it, and they refer to the App (its counters).
    haptics::server::App app(config);
    boost::asio::io_context ioc{1};
    std::shared_ptr<void> listener;
    const unsigned short port = haptics::server::StartListener(ioc, app, listener);
    app.Start();

    boost::asio::signal_set signals(ioc, SIGINT, SIGTERM);
    signals.async_wait([&](const boost::system::error_code&, int sig) {
      spdlog::info("signal {}: shutting down", sig);
      haptics::server::StopListener(listener);
      app.Shutdown();  // stops the loop, flushes recordings, closes streams
      ioc.stop();
    });

    spdlog::info("haptic-server: web root {}, {} real-time workers, sched_fifo={} memory_locked={}", config.web_root,
                 app.rt().worker_count(), app.rt().sched_fifo_granted(), app.rt().memory_locked());
    std::printf("listening on http://%s:%u/\n", config.bind.c_str(), port);
    if (app.token_generated()) {
      // As Jupyter does: the generated token in the URL; the dashboard keeps it.
      const bool any = config.bind == "0.0.0.0" || config.bind == "::";
      std::printf("dashboard: http://%s:%u/?token=%s\n", any ? "localhost" : config.bind.c_str(), port,
                  app.token().c_str());
    }
    std::fflush(stdout);
    ioc.run();
    spdlog::info("haptic-server: stopped");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "haptic-server: %s\n", e.what());
    return 1;
  }
  return 0;
}
