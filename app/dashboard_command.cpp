// `kneecosim dashboard`: the HTTP face of watch/dashboard_observer.h (app/dashboard_command.h).
// It knows the observer's plain structs only, never a topic or a wire type.

#include "app/dashboard_command.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <httplib.h>
#include <sys/socket.h>

#include <cerrno>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>

#include "dds/dds_options.h"
#include "model/errors.h"
#include "process/dds_cli.h"
#include "process/signals.h"
#include "watch/dashboard_observer.h"

#ifndef KNEECOSIM_WEB_DIR
#error "KNEECOSIM_WEB_DIR must name the folder with the dashboard's page (app/CMakeLists.txt)"
#endif

namespace kneecosim {
namespace {

namespace fs = std::filesystem;
using dashboard::DashboardObserver;
using dashboard::RunSnapshot;
using dashboard::TrajectoryPoint;
using Json = nlohmann::ordered_json;

/// With nothing new, a stream sends an SSE comment this often (so a dead client is noticed).
constexpr std::chrono::milliseconds kKeepAlive{1000};
/// At most this many updates per second per page: the data arrives in record batches anyway.
constexpr std::chrono::milliseconds kUpdatePeriod{100};
/// Most rows one `points` event carries (a page that connects late gets the history in parts).
constexpr std::size_t kMaxPointsPerEvent = 20000;
/// The first line of every event stream: a page whose stream broke reconnects after this many
/// milliseconds (the browsers' default is 3 s, long enough to look like a dead dashboard).
constexpr const char* kStreamRetry = "retry: 1000\n\n";

/// Everything `kneecosim dashboard` is told.
struct DashboardOptions {
  int domain = 0;
  std::string dds_transport = kDefaultDdsTransport;
  std::string run_id;
  std::string port = "8080";
  std::string bind = "127.0.0.1";
  std::string web_dir = KNEECOSIM_WEB_DIR;
  int plot_every = 10;
  DdsOptions multihost;  ///< --security, --discovery-server
};

/// "0".."65535" -> port; ConfigError naming the option, the value and what is valid otherwise.
int ParsePort(const std::string& text) {
  std::size_t used = 0;
  int port = -1;
  try {
    port = std::stoi(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || text.empty() || port < 0 || port > 65535) {
    throw ConfigError(fmt::format(
        "--port {}: expected a TCP port number 1..65535 (0: any free port; default 8080)", text));
  }
  return port;
}

/// Throws ConfigError unless `address` is a numeric IPv4 or IPv6 address.
void ValidateBind(const std::string& address) {
  unsigned char buffer[sizeof(in6_addr)];
  if (inet_pton(AF_INET, address.c_str(), buffer) == 1 ||
      inet_pton(AF_INET6, address.c_str(), buffer) == 1) {
    return;
  }
  throw ConfigError(
      fmt::format("--bind {}: expected an IPv4 or IPv6 address of this host (127.0.0.1, the "
                  "default: this host only; 0.0.0.0: every interface)",
                  address));
}

Json PointJson(const TrajectoryPoint& p) {
  return Json::array({p.step, p.t_s, p.left_q_rad, p.left_qdot_rad_s, p.right_q_rad,
                      p.right_qdot_rad_s, p.crank_theta_rad, p.crank_omega_rad_s});
}

Json RunJson(const RunSnapshot& run, const DashboardObserver& observer, bool with_scenario) {
  Json participants = Json::array();
  for (const auto& p : run.participants) {
    participants.push_back({{"role", p.role},
                            {"host", p.host},
                            {"pid", p.pid},
                            {"addresses", p.addresses},
                            {"phase", p.phase},
                            {"last_step", p.last_step}});
  }
  const auto& g = run.geometry;
  Json json = {
      {"run_id", run.run_id},
      {"scenario", run.scenario_name},
      {"status", run.status},
      {"reason", run.reason},
      {"step", run.step},
      {"step_count", run.step_count},
      {"step_s", run.step_s},
      {"t_s", run.t_s},
      {"t_end_s", run.t_end_s},
      {"steps_per_s", run.steps_per_s ? Json(*run.steps_per_s) : Json(nullptr)},
      {"real_time_factor", run.real_time_factor ? Json(*run.real_time_factor) : Json(nullptr)},
      {"iterations_per_window",
       run.iterations_per_window ? Json(*run.iterations_per_window) : Json(nullptr)},
      {"geometry",
       {{"kinematics", g.kinematics},
        {"crank_radius_m", g.crank_radius_m},
        {"thigh_length_m", g.thigh_length_m},
        {"shank_length_m", g.shank_length_m},
        {"hip_x_m", g.hip_x_m},
        {"hip_y_m", g.hip_y_m},
        {"q0_rad", g.q0_rad},
        {"amplitude_rad", g.amplitude_rad}}},
      {"participants", participants},
      {"first_seen_s", run.first_seen_s},
  };
  const std::vector<TrajectoryPoint> last = observer.Points(run.run_id, run.step - 1, 1);
  json["last"] = last.empty() ? Json(nullptr) : PointJson(last.front());
  if (with_scenario) json["scenario_json"] = run.scenario_json;
  return json;
}

std::string Event(const char* name, const Json& data) {
  return fmt::format("event: {}\ndata: {}\n\n", name, data.dump());
}

/// Makes `res` send `body` as it is, with a Content-Length: cpp-httplib compresses a response
/// body whenever the browser accepts it, with brotli at its slowest setting (uPlot took 0.7 s on
/// the loaded 2-core VM instead of 2 ms, on every page load, before the page could connect), but
/// never a content provider of known length.
void SendUncompressed(httplib::Response& res, std::string body, const std::string& content_type) {
  const auto bytes = std::make_shared<const std::string>(std::move(body));
  res.body.clear();
  res.headers.erase("Content-Type");
  res.set_content_provider(
      bytes->size(), content_type,
      [bytes](std::size_t offset, std::size_t length, httplib::DataSink& sink) {
        return sink.write(bytes->data() + offset, length);
      });
}

/// The web server: the page's files, a JSON snapshot and the event stream.
class DashboardServer {
 public:
  DashboardServer(const fs::path& web_dir, int plot_every) : plot_every_(plot_every) {
    server_.new_task_queue = [] { return new httplib::ThreadPool(32); };
    // cpp-httplib's default sets SO_REUSEPORT, with which a second dashboard binds the same port
    // and the kernel shares the connections out between the two: SO_REUSEADDR alone refuses a
    // port in use (and still allows a restart while old connections are in TIME_WAIT).
    server_.set_socket_options([](socket_t socket) {
      const int yes = 1;
      setsockopt(socket, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
    });
    if (!server_.set_mount_point("/", web_dir.string())) {
      throw ConfigError(fmt::format("--web-dir {}: not a folder", web_dir.string()));
    }
    server_.set_file_request_handler([](const httplib::Request&, httplib::Response& res) {
      SendUncompressed(res, std::move(res.body), res.get_header_value("Content-Type"));
    });
    // The dashboard only reads: any other method gets 405 at once, before cpp-httplib would
    // wait for a request body (a POST without Content-Length got no answer at all), and the
    // connection is closed so that an unread body is never taken for the next request.
    server_.set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
      if (req.method == "GET" || req.method == "HEAD")
        return httplib::Server::HandlerResponse::Unhandled;
      res.status = 405;
      res.set_header("Allow", "GET, HEAD");
      res.set_header("Connection", "close");
      res.set_content(
          fmt::format("{} is not allowed: the dashboard is read-only (GET, HEAD)\n", req.method),
          "text/plain");
      return httplib::Server::HandlerResponse::Handled;
    });
    server_.Get("/", [](const httplib::Request&, httplib::Response& res) {
      res.set_redirect("/dashboard.html");
    });
    server_.Get("/api/runs", [this](const httplib::Request&, httplib::Response& res) {
      Json runs = Json::array();
      for (const RunSnapshot& run : observer_->Runs())
        runs.push_back(RunJson(run, *observer_, true));
      res.set_header("Cache-Control", "no-store");
      SendUncompressed(res, runs.dump(), "application/json");
    });
    server_.Get("/events", [this](const httplib::Request&, httplib::Response& res) {
      res.set_header("Cache-Control", "no-store");
      auto cursor = std::make_shared<Cursor>();
      res.set_chunked_content_provider(
          "text/event-stream",
          [this, cursor](std::size_t, httplib::DataSink& sink) { return Stream(*cursor, sink); });
    });
  }

  /// Binds `address`:`port` (0: any free port) and returns the port; ConfigError on failure.
  int Bind(const std::string& address, int port) {
    errno = 0;
    const int bound = port == 0 ? server_.bind_to_any_port(address)
                                : (server_.bind_to_port(address, port) ? port : -1);
    if (bound <= 0) {
      const int error = errno;
      if (error == EADDRNOTAVAIL) {
        throw ConfigError(fmt::format(
            "--bind {}: cannot listen on it: not an address of this host (valid: 127.0.0.1, "
            "0.0.0.0 or an address of one of its interfaces)",
            address));
      }
      const std::string why = error == EADDRINUSE ? "the port is in use"
                              : error == EACCES
                                  ? "not permitted (ports below 1024 need privileges)"
                                  : "the port is in use, or --bind is not an address of this host";
      throw ConfigError(fmt::format(
          "--port {}: cannot listen on {}:{}: {} (choose another port, or 0: any free port)", port,
          address, port, why));
    }
    return bound;
  }

  /// Serves the data of `observer` until Stop().
  void Serve(const DashboardObserver& observer) {
    observer_ = &observer;
    server_.listen_after_bind();
  }

  void Stop() {
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
      stop_changed_.notify_all();
    }
    server_.stop();
  }

 private:
  /// What one page's stream has sent: the observer version, and per run the last step whose
  /// rows it has gone through.
  struct Cursor {
    bool started = false;  ///< kStreamRetry sent
    std::uint64_t version = 0;
    std::map<std::string, std::int64_t> sent_step;
  };

  bool Stopping() {
    std::lock_guard lock(mutex_);
    return stopping_;
  }

  /// One turn of a page's event stream: waits for news (at most kKeepAlive), sends the runs
  /// and every run's new rows (each plot_every-th step), then holds off for the rest of
  /// kUpdatePeriod. A new stream's first turn sends kStreamRetry and every run at once: the
  /// observer's version is never 0, so the page's first state never waits for news. False
  /// ends the stream (the page left, or the server stops).
  bool Stream(Cursor& cursor, httplib::DataSink& sink) {
    if (Stopping() || !sink.is_writable()) return false;
    if (!cursor.started) {
      cursor.started = true;
      if (!sink.write(kStreamRetry, std::strlen(kStreamRetry))) return false;
    }
    const auto turn_start = std::chrono::steady_clock::now();
    const std::uint64_t version = observer_->WaitForChange(cursor.version, kKeepAlive);
    if (Stopping()) return false;
    if (version == cursor.version) {
      static const std::string kComment = ": keep-alive\n\n";
      return sink.write(kComment.data(), kComment.size());
    }
    bool complete = true;
    Json runs = Json::array();
    std::string points_events;
    for (const RunSnapshot& run : observer_->Runs()) {
      runs.push_back(RunJson(run, *observer_, false));
      auto [sent, fresh] = cursor.sent_step.try_emplace(run.run_id, INT64_MIN);
      const std::vector<TrajectoryPoint> points =
          observer_->Points(run.run_id, sent->second, kMaxPointsPerEvent);
      if (points.empty()) continue;
      complete = complete && points.size() < kMaxPointsPerEvent;
      Json rows = Json::array();
      for (const TrajectoryPoint& point : points) {
        if (point.step % plot_every_ == 0) rows.push_back(PointJson(point));
      }
      sent->second = points.back().step;
      if (!rows.empty()) {
        points_events += Event("points", {{"run_id", run.run_id}, {"points", rows}});
      }
    }
    const std::string events = Event("runs", runs) + points_events;
    if (!sink.write(events.data(), events.size())) return false;
    // With rows left over, the next turn goes on at once (the version is not marked as seen).
    if (complete) cursor.version = version;
    std::unique_lock lock(mutex_);
    stop_changed_.wait_until(lock, turn_start + kUpdatePeriod, [&] { return stopping_; });
    return !stopping_;
  }

  const DashboardObserver* observer_ = nullptr;  ///< set by Serve, before any request
  const int plot_every_;
  httplib::Server server_;
  std::mutex mutex_;
  std::condition_variable stop_changed_;
  bool stopping_ = false;
};

int RunDashboard(const DashboardOptions& options) {
  // Everything is checked before anything is created.
  const int port = ParsePort(options.port);
  ValidateBind(options.bind);
  if (options.plot_every < 1) {
    throw ConfigError(
        fmt::format("--plot-every {}: expected a whole number >= 1", options.plot_every));
  }
  DdsOptions dds = options.multihost;
  dds.domain_id = options.domain;
  dds.transport = ParseDdsTransport(options.dds_transport);
  if (!options.run_id.empty()) ValidateRunId(options.run_id);
  dds.run_id = options.run_id;
  dds.identity = "observer";
  dds.discovery_super_client = true;  // a tool sees every participant of a Discovery Server
  ValidateMultihostOptions(dds);
  const fs::path web_dir = options.web_dir;
  if (!fs::is_regular_file(web_dir / "dashboard.html")) {
    throw ConfigError(
        fmt::format("--web-dir {}: has no dashboard.html (the build copies web/ "
                    "there; default {})",
                    web_dir.string(), KNEECOSIM_WEB_DIR));
  }
  if (!fs::is_regular_file(web_dir / "uPlot.iife.min.js")) {
    fmt::print(stderr,
               "dashboard: {} has no uPlot.iife.min.js: the plots stay empty (run `npm ci` in "
               "web/, then rebuild; scripts/install-deps.sh does)\n",
               web_dir.string());
  }

  InstallStopSignalHandlers();
  DashboardServer server(web_dir, options.plot_every);
  // The port before the DDS participant: a bad port or one in use joins nobody's domain.
  const int bound = server.Bind(options.bind, port);
  DashboardObserver observer(dds);
  const StopSubscription stop([&](int) {
    observer.Close();
    server.Stop();
  });
  const std::string host =
      options.bind.find(':') == std::string::npos ? options.bind : "[" + options.bind + "]";
  fmt::print("dashboard: serving http://{}:{}/ (domain {}, --dds-transport {}{}); Ctrl-C stops\n",
             host, bound, dds.domain_id, DdsTransportName(dds.transport),
             dds.run_id.empty() ? "" : ", run " + dds.run_id);
  std::fflush(stdout);
  server.Serve(observer);
  observer.Close();
  fmt::print(stderr, "dashboard: stopped\n");
  return 0;
}

}  // namespace
}  // namespace kneecosim

namespace kneecosim {

void AddDashboardCommand(CLI::App& app, std::function<int()>& action) {
  const auto options = std::make_shared<DashboardOptions>();
  CLI::App* command = app.add_subcommand(
      "dashboard",
      "Serve a live web page of every run on a DDS domain: participants, status, steps/s, plots "
      "of both knees and the crank, an animated stick figure (passive; GET only)");
  command->add_option("--domain", options->domain, "DDS domain id of the runs")
      ->check(WholeNumberIn(0, 232));
  command->add_option("--dds-transport", options->dds_transport, kDdsTransportHelp)
      ->check(OneOf(DdsTransportChoices()));
  command->add_option("--run-id", options->run_id, "Only this run (default: every run seen)");
  command
      ->add_option("--port", options->port,
                   "TCP port of the page (default 8080; 0: any free port, printed)")
      ->check(WholeNumberIn(0, 65535));
  command->add_option("--bind", options->bind,
                      "Address to listen on (default 127.0.0.1: this host only; 0.0.0.0: every "
                      "interface)");
  command
      ->add_option("--plot-every", options->plot_every,
                   "Send every Nth step to the plots (default 10)")
      ->check(WholeNumberIn(1, 1000000));
  command->add_option(
      "--web-dir", options->web_dir,
      std::string("Folder with the page's files (default: the build's ") + KNEECOSIM_WEB_DIR + ")");
  AddMultihostOptions(*command, options->multihost);
  command->callback([options, &action] { action = [options] { return RunDashboard(*options); }; });
}

}  // namespace kneecosim
