// Listening on the bus: each process's heartbeat (RRR_PROCESS) and its own status message, with
// their receive times and the lower envelope of (receive time - stamp) for the clock check.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>

#include <lcm/lcm-cpp.hpp>

#include "probes.hpp"
#include "rrr/bridge/bridge_node.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr/system/status_words.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/encoder_feedback_t.hpp"
#include "rrr_msgs/process_info_t.hpp"
#include "rrr_msgs/serial_bridge_status_t.hpp"
#include "rrr_msgs/vision_status_t.hpp"

namespace rrr::doctor {

namespace {

// ", gain 38.2 e-/DN (measured, +-0.8 % from 1200 still frames)": what the centroid weights use.
std::string vision_gain_words(const rrr_msgs::vision_status_t& m) {
  if (m.gain_source.empty()) return "";  // a service from before the gain estimate
  char b[160];
  if (m.gain_estimate_e_per_dn > 0)
    std::snprintf(b, sizeof b, ", gain %.4g e-/DN (%s; estimate %.4g +-%.1f %% from %lld still frames)", m.gain_e_per_dn,
                  m.gain_source.c_str(), m.gain_estimate_e_per_dn, 100 * m.gain_estimate_rel_sigma,
                  static_cast<long long>(m.gain_estimate_frames));
  else
    std::snprintf(b, sizeof b, ", gain %.4g e-/DN (%s)", m.gain_e_per_dn, m.gain_source.c_str());
  return b;
}

class Listener {
 public:
  explicit Listener(BusReport& r) : r_(r) {}

  void on_process(const lcm::ReceiveBuffer* rb, const std::string&, const rrr_msgs::process_info_t* m) {
    Seen& s = r_.seen[m->name];
    ++s.heartbeats;
    s.last_heartbeat_us = rb->recv_utime;
    s.version = m->version;
    s.hostname = m->hostname;
    s.clock = m->clock;
    s.pid = m->pid;
    s.started_utime = m->started_utime;
    const int64_t off = rb->recv_utime - m->utime;
    s.min_offset_us = s.min_offset_us ? std::min(*s.min_offset_us, off) : off;
  }
  void on_controller(const lcm::ReceiveBuffer* rb, const std::string&, const rrr_msgs::controller_status_t* m) {
    Seen& s = status_of("rrr-controller", rb);
    s.boot_id = m->boot_id;
    s.state = std::string(system::state_name(m->state)) + ", last reason " + system::reason_name(m->stop_reason);
    s.unhealthy = false;
  }
  void on_vision(const lcm::ReceiveBuffer* rb, const std::string&, const rrr_msgs::vision_status_t* m) {
    Seen& s = status_of("rrr-vision", rb);
    s.state = m->source + " " + m->state + ", " + std::to_string(m->frames_measured) + " frames measured" +
              vision_gain_words(*m);
    s.unhealthy = m->connected == 0;
  }
  void on_bridge(const lcm::ReceiveBuffer* rb, const std::string&, const rrr_msgs::serial_bridge_status_t* m) {
    Seen& s = status_of("rrr-serial-bridge", rb);
    s.boot_id = m->firmware_boot_id;
    s.state = std::string(m->link_up ? "link up" : "link down") + ", " + std::to_string(m->frames_from_firmware) +
              " frames from the firmware";
    s.unhealthy = m->link_up == 0;
    r_.bridge_link_up = m->link_up != 0;
    r_.bridge_frames_from_firmware = m->frames_from_firmware;
  }
  void on_encoder(const lcm::ReceiveBuffer* rb, const std::string&, const rrr_msgs::encoder_feedback_t* m) {
    Seen& s = status_of("rrr-stage", rb);
    s.boot_id = m->boot_id;
    s.state = m->fault ? "drive fault " + std::to_string(m->fault) : std::string("drives healthy");
    s.unhealthy = m->fault != 0;
  }

 private:
  Seen& status_of(const std::string& process, const lcm::ReceiveBuffer* rb) {
    Seen& s = r_.seen[process];
    ++s.statuses;
    s.last_status_us = rb->recv_utime;
    return s;
  }
  BusReport& r_;
};

// Whether one of `expected` or of the processes heard has not yet sent both its heartbeat and
// its status.
bool one_unheard(const BusReport& r, const std::vector<std::string>& expected) {
  auto unheard = [](const Seen& s) { return s.heartbeats == 0 || s.statuses == 0; };
  for (const std::string& p : expected) {
    const auto it = r.seen.find(p);
    if (it == r.seen.end() || unheard(it->second)) return true;
  }
  return std::any_of(r.seen.begin(), r.seen.end(), [&](const auto& kv) { return unheard(kv.second); });
}

}  // namespace

BusReport listen_bus(const std::string& lcm_url, double listen_s, const std::vector<std::string>& expected) {
  BusReport r;
  lcm::LCM lcm(lcm_url);
  if (!lcm.good()) {
    r.error = "cannot open LCM at " + lcm_url;
    return r;
  }
  r.opened = true;
  Listener l(r);
  lcm.subscribe(channels::kProcess, &Listener::on_process, &l);
  lcm.subscribe(channels::kStatus, &Listener::on_controller, &l);
  lcm.subscribe(channels::kVisionStatus, &Listener::on_vision, &l);
  lcm.subscribe(bridge::kChannelBridgeStatus, &Listener::on_bridge, &l);
  lcm.subscribe(channels::kEncoder, &Listener::on_encoder, &l)->setQueueCapacity(10000);
  const int64_t start = wall_us();
  const int64_t end = start + static_cast<int64_t>(listen_s * 1e6);
  // A shorter listen goes on while a process has not yet sent its heartbeat (once per second) or
  // its status (the slowest, the vision's, twice per second): none by then is none at all.
  const int64_t heartbeat_end = start + kHeartbeatWaitUs;
  for (int64_t now = start; now < end || (now < heartbeat_end && one_unheard(r, expected)); now = wall_us()) {
    const int64_t until = now < end ? end : heartbeat_end;
    lcm.handleTimeout(static_cast<int>(std::min<int64_t>(100, (until - now) / 1000 + 1)));
  }
  r.ended_us = wall_us();
  r.listened_us = r.ended_us - start;
  return r;
}

}  // namespace rrr::doctor
