#include "rrr/view/snapshot.hpp"

#include <cmath>

#include "json_writer.hpp"
#include "rrr/system/status_words.hpp"

namespace rrr::view {
namespace {

using S = rrr_msgs::controller_status_t;
using system::reason_name;
using system::state_name;

double age_ms(int64_t heard_us, int64_t now_us) { return static_cast<double>(now_us - heard_us) * 1e-3; }

void write_preview(JsonWriter& j, const Heard<rrr_msgs::vision_preview_t>& h, int64_t now_us) {
  const rrr_msgs::vision_preview_t& p = h.msg;
  j.begin_object()
      .field("age_ms", age_ms(h.heard_us, now_us))
      .field("frame_seq", p.frame_seq)
      .field("source", p.source)
      .field("frame_width", p.frame_width)
      .field("frame_height", p.frame_height)
      .field("sensor_bits", int{p.sensor_bits})
      .field("full_scale_dn", p.full_scale_dn)
      .field("reduction", p.reduction)
      .field("jpeg_size", p.jpeg_size)
      .field("pose_status", int{p.pose_status})
      .field("encode_us", p.encode_us);
  j.key("markers").begin_array();
  for (const rrr_msgs::marker_preview_t& m : p.markers) {
    j.begin_object()
        .field("id", int{m.id})
        .field("found", m.found != 0)
        .field("cx_px", m.cx_px)
        .field("cy_px", m.cy_px)
        .field("sigma_px", m.sigma_px)
        .field("peak_dn", m.peak_dn)
        .field("saturated", m.saturated != 0)
        .field("blob_width_px", m.blob_width_px)
        .field("crop_x", m.crop_x)
        .field("crop_y", m.crop_y)
        .field("crop_width", m.crop_width)
        .field("crop_height", m.crop_height)
        .field("has_crop", m.png_size > 0)
        .end_object();
  }
  j.end_array().end_object();
}

void write_pose(JsonWriter& j, const Heard<rrr_msgs::pose_measurement_t>& h, int64_t now_us) {
  const rrr_msgs::pose_measurement_t& p = h.msg;
  j.begin_object()
      .field("age_ms", age_ms(h.heard_us, now_us))
      .field("seq", p.seq)
      .field("x_um", p.x_nm * 1e-3)
      .field("y_um", p.y_nm * 1e-3)
      .field("phi_urad", p.phi_nrad * 1e-3)
      .field("sigma_x_um", p.sigma_x_nm * 1e-3)
      .field("sigma_y_um", p.sigma_y_nm * 1e-3)
      .field("sigma_phi_urad", p.sigma_phi_nrad * 1e-3)
      .field("residual_um", p.residual_nm * 1e-3)
      .field("markers", int{p.markers})
      .field("status", int{p.status})
      .field("processing_us", p.processing_us)
      .end_object();
}

void write_target(JsonWriter& j, const Heard<rrr_msgs::move_request_t>& h, int64_t now_us) {
  const rrr_msgs::move_request_t& m = h.msg;
  j.begin_object()
      .field("age_ms", age_ms(h.heard_us, now_us))
      .field("request_id", m.request_id)
      .field("controller", m.controller == rrr_msgs::move_request_t::CONTROLLER_PI ? "pi" : "fuzzy-pi")
      .field("x_um", m.x_nm * 1e-3)
      .field("y_um", m.y_nm * 1e-3)
      .field("phi_urad", m.phi_nrad * 1e-3)
      .field("tolerance_xy_um", m.tolerance_xy_nm * 1e-3)
      .field("tolerance_phi_urad", m.tolerance_phi_nrad * 1e-3)
      .field("max_adjustments", int{m.max_adjustments})
      .end_object();
}

void write_status(JsonWriter& j, const Heard<S>& h, int64_t now_us) {
  const S& s = h.msg;
  j.begin_object()
      .field("age_ms", age_ms(h.heard_us, now_us))
      .field("boot_id", s.boot_id)
      .field("request_id", s.request_id)
      .field("state", state_name(s.state))
      .field("reason", reason_name(s.stop_reason))
      .field("adjustments", int{s.adjustments})
      .field("error_x_um", s.error_x_nm * 1e-3)
      .field("error_y_um", s.error_y_nm * 1e-3)
      .field("error_phi_urad", s.error_phi_nrad * 1e-3)
      .field("first_move_error_x_um", s.first_move_error_x_nm * 1e-3)
      .field("first_move_error_y_um", s.first_move_error_y_nm * 1e-3)
      .field("refused_request_id", s.refused_request_id)
      .field("refused_reason", reason_name(s.refused_reason))
      .field("model_id", s.model_id)
      .end_object();
}

void write_trace(JsonWriter& j, const ViewState& s) {
  j.begin_object().field("request_id", s.trace_request_id);
  j.key("points").begin_array();
  for (const TracePoint& p : s.trace) {
    j.begin_object()
        .field("adjustments", p.adjustments)
        .field("error_x_um", p.error_x_um)
        .field("error_y_um", p.error_y_um)
        .field("error_phi_urad", p.error_phi_urad)
        .end_object();
  }
  j.end_array().end_object();
}

// One row of the health table: a process, what its own status says of it, and how old that is.
struct HealthRow {
  std::string state, reason, boot;
  double status_age_ms = -1;  // -1: no status message of its own
};

HealthRow health_of(const ViewState& s, const std::string& name, int64_t now_us) {
  HealthRow r;
  if (name == "rrr-controller" && s.status) {
    r = {state_name(s.status->msg.state), reason_name(s.status->msg.stop_reason),
         std::to_string(s.status->msg.boot_id), age_ms(s.status->heard_us, now_us)};
  } else if (name == "rrr-vision" && s.vision) {
    r = {s.vision->msg.connected ? "connected" : "camera lost", s.vision->msg.state, "", age_ms(s.vision->heard_us, now_us)};
  } else if (name == "rrr-stage" && s.encoder) {
    r = {s.encoder->msg.fault == 0 ? "drives healthy" : "drive fault " + std::to_string(s.encoder->msg.fault), "",
         std::to_string(s.encoder->msg.boot_id), age_ms(s.encoder->heard_us, now_us)};
  } else if (name == "rrr-serial-bridge" && s.bridge) {
    r = {s.bridge->msg.link_up ? "link up" : "link down", "", "firmware " + std::to_string(s.bridge->msg.firmware_boot_id),
         age_ms(s.bridge->heard_us, now_us)};
  } else if (name == "rrr-view") {
    r.state = "serving";
  }
  return r;
}

void write_processes(JsonWriter& j, const ViewState& s, int64_t now_us) {
  j.begin_array();
  for (const auto& [name, h] : s.processes) {
    const HealthRow r = health_of(s, name, now_us);
    j.begin_object()
        .field("name", name)
        .field("age_ms", age_ms(h.heard_us, now_us))
        .field("pid", h.msg.pid)
        .field("hostname", h.msg.hostname)
        .field("version", h.msg.version)
        .field("clock", h.msg.clock)
        .field("boot", r.boot.empty() ? "pid " + std::to_string(h.msg.pid) : r.boot)
        .field("state", r.state)
        .field("reason", r.reason)
        .field("status_age_ms", r.status_age_ms)
        .end_object();
  }
  // The firmware as controller has no heartbeat of its own: its status is its sign of life.
  if (s.status && s.processes.count("rrr-controller") == 0) {
    const S& st = s.status->msg;
    j.begin_object()
        .field("name", "controller (no heartbeat: firmware?)")
        .field("age_ms", age_ms(s.status->heard_us, now_us))
        .field("pid", int64_t{0})
        .field("hostname", "")
        .field("version", "")
        .field("clock", "")
        .field("boot", std::to_string(st.boot_id))
        .field("state", state_name(st.state))
        .field("reason", reason_name(st.stop_reason))
        .field("status_age_ms", age_ms(s.status->heard_us, now_us))
        .end_object();
  }
  j.end_array();
}

// The counters that say something is wrong, each with where it comes from.
void write_counters(JsonWriter& j, const ViewState& s, const CommandCounters& c) {
  j.begin_object();
  if (s.status) {
    const S& st = s.status->msg;
    j.field("controller: measurements refused", int64_t{st.measurements_rejected})
        .field("controller: messages dropped", int64_t{st.messages_dropped})
        .field("controller: inbox overflows", int64_t{st.inbox_overflows})
        .field("controller: requests refused", int64_t{st.requests_refused})
        .field("controller: encoder readings refused", int64_t{st.encoder_readings_rejected})
        .field("serial line: CRC errors", int64_t{st.link_crc_errors})
        .field("serial line: framing errors", int64_t{st.link_framing_errors})
        .field("serial line: overruns", int64_t{st.link_overruns});
  }
  if (s.bridge) {
    const rrr_msgs::serial_bridge_status_t& b = s.bridge->msg;
    j.field("bridge: link downs", int64_t{b.link_downs})
        .field("bridge: CRC errors", int64_t{b.crc_errors})
        .field("bridge: framing errors", int64_t{b.framing_errors})
        .field("bridge: messages dropped", int64_t{b.lcm_overflowed} + b.lcm_undecodable);
  }
  if (s.vision) {
    const rrr_msgs::vision_status_t& v = s.vision->msg;
    j.field("vision: frames without a pose", v.no_pose)
        .field("camera: incomplete frames", v.frames_incomplete)
        .field("camera: reconnects", v.reconnects)
        .field("vision: gain source", v.gain_source)
        .field("vision: gain, e-/DN", v.gain_e_per_dn)
        .field("vision: gain estimate, e-/DN", v.gain_estimate_e_per_dn)
        .field("vision: gain estimate 1-sigma, %", 100 * v.gain_estimate_rel_sigma)
        .field("vision: gain estimate still frames", v.gain_estimate_frames);
  }
  j.field("view: undecodable messages", s.undecodable)
      .field("view: commands refused",
             c.refused_no_token + c.refused_bad_token + c.refused_host + c.refused_origin + c.refused_malformed)
      .end_object();
}

void write_server(JsonWriter& j, const ServerFacts& f) {
  const CommandCounters& c = f.counters;
  j.begin_object()
      .field("read_only", f.read_only)
      .field("listen", f.listen)
      .field("last_command", f.last_command)
      .field("moves_sent", c.moves_sent)
      .field("stops_sent", c.stops_sent)
      .field("refused_no_token", c.refused_no_token)
      .field("refused_bad_token", c.refused_bad_token)
      .field("refused_host", c.refused_host)
      .field("refused_origin", c.refused_origin)
      .field("refused_malformed", c.refused_malformed)
      .end_object();
}

template <class Msg, class Write>
void optional_field(JsonWriter& j, const char* key, const std::optional<Heard<Msg>>& h, int64_t now_us, Write write) {
  j.key(key);
  if (h) {
    write(j, *h, now_us);
  } else {
    j.null();
  }
}

}  // namespace

void take_status(ViewState& s, const S& m, int64_t heard_us) {
  s.status = Heard<S>{m, heard_us};
  if (m.request_id != s.trace_request_id) {
    s.trace_request_id = m.request_id;
    s.trace.clear();
    s.evaluations = {};
  }
  if (s.evaluations.step(m.state)) {
    s.trace.push_back({static_cast<int>(s.trace.size()), m.error_x_nm * 1e-3, m.error_y_nm * 1e-3, m.error_phi_nrad * 1e-3});
  }
}

void take_move_request(ViewState& s, const rrr_msgs::move_request_t& m, int64_t heard_us) {
  if (m.command == rrr_msgs::move_request_t::COMMAND_ABORT) {
    s.abort = Heard<rrr_msgs::move_request_t>{m, heard_us};
  } else {
    s.move = Heard<rrr_msgs::move_request_t>{m, heard_us};
  }
}

std::string snapshot_json(const ViewState& s, const ServerFacts& f, int64_t now_us) {
  JsonWriter j;
  j.begin_object().field("now_us", now_us);
  optional_field(j, "preview", s.preview, now_us, write_preview);
  optional_field(j, "pose", s.pose, now_us, write_pose);
  optional_field(j, "target", s.move, now_us, write_target);
  optional_field(j, "status", s.status, now_us, write_status);
  j.key("trace");
  write_trace(j, s);
  j.key("processes");
  write_processes(j, s, now_us);
  j.key("counters");
  write_counters(j, s, f.counters);
  j.key("server");
  write_server(j, f);
  j.end_object();
  return j.str();
}

}  // namespace rrr::view
