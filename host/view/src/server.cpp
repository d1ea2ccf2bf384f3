// The HTTP side of rrr-view (cpp-httplib): every request's Host is checked first; commands then
// need the same origin and the token, and a well-formed form, before they are queued for the node.
#include <chrono>
#include <stdexcept>

#include "rrr/view/view_node.hpp"

// Last: it includes <resolv.h>, whose `_res` macro breaks Eigen's headers (a parameter named _res).
#include <httplib.h>

namespace rrr::view {
namespace {

using httplib::Request;
using httplib::Response;

void refuse(Response& res, int status, const std::string& why) {
  res.status = status;
  res.set_content("rrr-view: error: " + why + "\n", "text/plain");
}

// What every answer carries: never framed by another page, never sniffed, never cached.
void common_headers(Response& res) {
  res.set_header("X-Frame-Options", "DENY");
  res.set_header("X-Content-Type-Options", "nosniff");
  res.set_header("Cache-Control", "no-store");
  res.set_header("Content-Security-Policy",
                 "default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; img-src 'self'; "
                 "connect-src 'self'; form-action 'none'; frame-ancestors 'none'; base-uri 'none'");
}

}  // namespace

ViewServer::ViewServer(const ServerParams& p, ViewShared& shared)
    : p_(p), shared_(shared), http_(std::make_unique<httplib::Server>()) {
  if (!p_.read_only && p_.token.empty()) throw std::invalid_argument("a server that takes commands needs a token");
  http_->set_payload_max_length(kMaxBodyBytes);
  http_->set_read_timeout(5, 0);
  routes();
  if (!p_.read_only) command_routes();
  const std::string& a = p_.listen.address;
  port_ = p_.listen.port == 0 ? http_->bind_to_any_port(a) : (http_->bind_to_port(a, p_.listen.port) ? p_.listen.port : -1);
  if (port_ <= 0) {
    throw std::runtime_error("cannot listen on " + a + ":" + std::to_string(p_.listen.port) +
                             " (in use, or not an address of this machine; --listen another)");
  }
  thread_ = std::thread([this] { http_->listen_after_bind(); });
}

ViewServer::~ViewServer() {
  stopping_ = true;
  http_->stop();
  if (thread_.joinable()) thread_.join();
}

void ViewServer::routes() {
  // Against DNS rebinding: a page from another name that resolves to this address sends its own
  // name as Host. Checked before any route, reads included (the feed tells where the stage is).
  http_->set_pre_routing_handler([this](const Request& req, Response& res) {
    common_headers(res);
    if (host_allowed(req.get_header_value("Host"), p_.listen.address, port_)) return httplib::Server::HandlerResponse::Unhandled;
    {
      std::lock_guard<std::mutex> lock(shared_.m);
      ++shared_.counters.refused_host;
    }
    refuse(res, 403, "Host '" + req.get_header_value("Host").substr(0, 80) +
                         "' is not this server's address (open it as http://" + p_.listen.address + ":" +
                         std::to_string(port_) + "/)");
    return httplib::Server::HandlerResponse::Handled;
  });
  http_->set_error_handler([this](const Request&, Response& res) {
    if (!res.body.empty()) return;
    if (res.status == 413) {
      std::lock_guard<std::mutex> lock(shared_.m);
      ++shared_.counters.refused_malformed;
      refuse(res, 413, "request body over " + std::to_string(kMaxBodyBytes) + " bytes");
    } else if (res.status == 400) {
      std::lock_guard<std::mutex> lock(shared_.m);
      ++shared_.counters.refused_malformed;
      refuse(res, 400, "malformed HTTP request (a POST needs a Content-Length)");
    } else if (res.status == 404) {
      refuse(res, 404, "no such page" + std::string(p_.read_only ? " (read-only: no commands)" : ""));
    } else {
      refuse(res, res.status, "HTTP " + std::to_string(res.status));
    }
  });
  http_->Get("/", [](const Request&, Response& res) { res.set_content(kPageHtml, "text/html; charset=utf-8"); });
  http_->Get("/snapshot.json", [this](const Request&, Response& res) {
    std::lock_guard<std::mutex> lock(shared_.m);
    res.set_content(shared_.snapshot, "application/json");
  });
  // Server-sent events: the snapshot each time the node makes one (~5 Hz).
  http_->Get("/feed", [this](const Request&, Response& res) {
    res.set_chunked_content_provider("text/event-stream", [this, sent = int64_t{-1}](size_t, httplib::DataSink& sink) mutable {
      while (!stopping_) {
        std::string data;
        {
          std::lock_guard<std::mutex> lock(shared_.m);
          if (shared_.snapshot_seq != sent) {
            sent = shared_.snapshot_seq;
            data = "data: " + shared_.snapshot + "\n\n";
          }
        }
        if (!data.empty()) return sink.write(data.data(), data.size());
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      sink.done();
      return false;
    });
  });
  http_->Get("/preview.jpg", [this](const Request&, Response& res) {
    std::shared_ptr<const rrr_msgs::vision_preview_t> p;
    {
      std::lock_guard<std::mutex> lock(shared_.m);
      p = shared_.preview;
    }
    if (!p || p->jpeg.empty()) return refuse(res, 404, "no preview heard on RRR_VISION_PREVIEW yet (rrr-vision --preview-hz)");
    res.set_content(std::string(p->jpeg.begin(), p->jpeg.end()), "image/jpeg");
  });
  http_->Get(R"(/crop/(\d{1,3})\.png)", [this](const Request& req, Response& res) {
    std::shared_ptr<const rrr_msgs::vision_preview_t> p;
    {
      std::lock_guard<std::mutex> lock(shared_.m);
      p = shared_.preview;
    }
    const size_t i = std::stoul(req.matches[1]);
    if (!p || i >= p->markers.size() || p->markers[i].png.empty()) return refuse(res, 404, "no such crop in the last preview");
    const auto& png = p->markers[i].png;
    res.set_content(std::string(png.begin(), png.end()), "image/png");
  });
}

void ViewServer::command_routes() {
  // Same origin, the token, then the form: the first that fails answers, counted.
  auto authorise = [this](const Request& req, Response& res) {
    const std::string origin = req.get_header_value("Origin");
    const std::string given = req.has_header("Authorization") ? bearer_token(req.get_header_value("Authorization"))
                                                               : req.get_param_value("token");
    std::lock_guard<std::mutex> lock(shared_.m);
    if (!origin_allowed(origin, req.get_header_value("Host"))) {
      ++shared_.counters.refused_origin;
      refuse(res, 403, "Origin '" + origin.substr(0, 80) + "' is not this page's: commands come from this page only");
    } else if (given.empty()) {
      ++shared_.counters.refused_no_token;
      refuse(res, 401, "moving and stopping need the token (printed on rrr-view's ready line): "
                       "Authorization: Bearer TOKEN or a token field");
      res.set_header("WWW-Authenticate", "Bearer");
    } else if (!token_matches(given, p_.token)) {
      ++shared_.counters.refused_bad_token;
      refuse(res, 403, "wrong token");
    } else {
      return true;
    }
    return false;
  };
  auto queue = [this](Response& res, Command c, const std::string& said) {
    std::lock_guard<std::mutex> lock(shared_.m);
    if (shared_.commands.size() >= kMaxQueuedCommands) return refuse(res, 503, "too many commands waiting; try again");
    shared_.commands.push_back(std::move(c));
    res.set_content(said + "\n", "text/plain");
  };
  auto form_only = [this](const Request& req, Response& res) {
    if (req.get_header_value("Content-Type").rfind("application/x-www-form-urlencoded", 0) == 0 || req.body.empty()) return true;
    std::lock_guard<std::mutex> lock(shared_.m);
    ++shared_.counters.refused_malformed;
    refuse(res, 415, "the body must be a form (application/x-www-form-urlencoded)");
    return false;
  };
  http_->Post("/move", [=, this](const Request& req, Response& res) {
    if (!authorise(req, res) || !form_only(req, res)) return;
    Command c;
    if (const auto e = parse_move_form(req.params, c.move)) {
      {
        std::lock_guard<std::mutex> lock(shared_.m);
        ++shared_.counters.refused_malformed;
      }
      return refuse(res, 400, e->what);
    }
    queue(res, std::move(c), "move accepted");
  });
  http_->Post("/stop", [=](const Request& req, Response& res) {
    if (!authorise(req, res) || !form_only(req, res)) return;
    Command c;
    c.stop = true;
    queue(res, std::move(c), "stop accepted");
  });
}

}  // namespace rrr::view
