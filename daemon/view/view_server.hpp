// The operator's live view: a web page (daemon/view/page/) served by
// demtrackd and `demtrack replay` over HTTP, fed over a WebSocket at its
// own rate (ViewOptions::rate_hz, ≤ 60 Hz), whatever the pipeline's.
//
// HTTP and WebSocket framing are civetweb's (Debian's libcivetweb);
// routing, file checks and control are ours (view_request.hpp).
//
// Threads, and why the pipeline never waits for a client:
//   - the pipeline thread calls offer_frame(): at most rate_hz times per
//     second of frame time it copies the frame into one slot under a
//     try_lock (busy: that frame is skipped, the next one comes);
//   - the feed thread wakes rate_hz times a second, encodes the newest
//     frame once (view_messages.hpp) and the status when it changed, and
//     pushes the shared message into every client's bounded queue
//     (drop-oldest, ViewOptions::client_queue, counted per client);
//   - each WebSocket client has a writer thread that sends from its queue;
//     a client that reads slowly or never blocks only its own writer;
//   - civetweb's worker threads answer HTTP requests and read what clients
//     send (pings; anything else is counted and ignored).
//
// Control (POST /api/calibrate, /api/reset-heading) is answered only for
// loopback peers (403 with the reason otherwise); the station refuses with
// a reason (409) while a calibration runs.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "daemon/status/station_status.hpp"
#include "daemon/view/view_options.hpp"
#include "fusion/frame.hpp"

struct mg_context;
struct mg_connection;

namespace demtrack::daemon {

class ViewServer {
 public:
  /// Each returns "" when the action started, else why it was refused.
  struct Controls {
    std::function<std::string()> calibrate;
    std::function<std::string()> reset_heading;
  };

  /// Listens on options.address:port and starts the feed thread. nullptr
  /// with `error` (one line: the address and the OS's reason, or the
  /// missing page folder) when it cannot.
  static std::unique_ptr<ViewServer> start(const ViewOptions& options, std::string scene_json,
                                           Controls controls, std::string& error);
  ~ViewServer();  ///< stop()
  ViewServer(const ViewServer&) = delete;
  ViewServer& operator=(const ViewServer&) = delete;

  /// Pipeline thread: never waits (see above). Frames in increasing time.
  void offer_frame(const fusion::Frame& frame);
  /// The status JSON (daemon/status/status_json.hpp), any thread: sent to
  /// every client when it changed, and served at /api/status.
  void publish_status(std::string status_json);

  /// The port it listens on (the chosen one when ViewOptions::port was 0).
  std::uint16_t port() const { return port_; }
  /// "http://127.0.0.1:8080/".
  std::string url() const;
  /// The server's own line ("view http://…": messages encoded, frames the
  /// clients lost, bad requests and refused clients as errors with the
  /// newest reason) and one per connected client ("view:127.0.0.1:51012":
  /// messages sent, dropped from its queue, send errors), for
  /// StationStatus::outputs.
  std::vector<OutputStatus> status() const;
  /// WebSocket clients connected now.
  std::size_t clients() const;

  /// Closes every connection and joins the threads. Idempotent.
  void stop();

  // civetweb's callbacks (C linkage trampolines in the .cpp); not for users.
  struct Client;
  int handle_request(mg_connection* conn);
  int ws_connect(const mg_connection* conn);
  void ws_ready(mg_connection* conn);
  int ws_data(mg_connection* conn, int bits, const char* data, std::size_t len);
  void ws_close(const mg_connection* conn);
  void note_error(const std::string& reason);

 private:
  ViewServer(const ViewOptions& options, std::string scene_json, Controls controls);
  void feed_thread();
  void broadcast(const std::shared_ptr<const std::string>& message);
  int serve_file(mg_connection* conn, const std::string& folder, const std::string& file);
  int serve_control(mg_connection* conn, const std::function<std::string()>& action,
                    const char* what);

  ViewOptions options_;
  std::string scene_message_;
  Controls controls_;
  mg_context* ctx_ = nullptr;
  std::uint16_t port_ = 0;
  std::int64_t period_ns_ = 0;

  // Pipeline thread → feed thread: the newest frame.
  std::mutex frame_mutex_;
  fusion::Frame latest_{};
  bool latest_fresh_ = false;
  std::int64_t next_due_ns_ = 0;  // pipeline thread only: the next frame time to take
  std::atomic<std::uint64_t> frames_skipped_busy_{0};

  mutable std::mutex status_mutex_;
  std::string status_json_ = "{}";
  std::uint64_t status_version_ = 0;

  mutable std::mutex clients_mutex_;
  std::map<const mg_connection*, std::shared_ptr<Client>> clients_;
  std::uint64_t gone_dropped_ = 0;  // drops of clients that left

  std::atomic<std::uint64_t> encoded_{0};
  std::atomic<std::uint64_t> bad_requests_{0};
  std::atomic<std::uint64_t> refused_clients_{0};
  std::atomic<std::uint64_t> ignored_messages_{0};
  mutable std::mutex error_mutex_;
  std::string last_error_;

  std::atomic<bool> stopping_{false};
  std::thread feed_;
};

}  // namespace demtrack::daemon
