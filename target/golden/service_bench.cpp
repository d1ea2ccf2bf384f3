#include "service_bench.hpp"

#include "rrr/core/kinematics.hpp"
#include "rrr/core/units.hpp"

namespace rrr::golden {

namespace msg = core::msg;

void bench_start(ServiceBench& b) noexcept {
  b.enc_seq = b.pose_seq = b.next_frame_us = 0;
  b.max_step_bam = 0;
  core::service_init(b.st, b.cfg);
  core::PreparedModel pm;
  core::prepare_model(b.cfg.initial_model, pm);
  b.joints = core::inverse_kinematics(pm, core::PoseFx{}).theta;
}

core::ServiceOutputs bench_tick(ServiceBench& b, int64_t t_us, const core::TickMessages& extra,
                                msg::EncoderFeedback* encoders, msg::PoseMeasurement* poses) noexcept {
  size_t n_enc = 0;
  if (b.drives_on) {
    msg::EncoderFeedback& e = encoders[n_enc++];
    e = msg::EncoderFeedback{};
    e.utime = t_us - 1000;
    e.seq = ++b.enc_seq;
    e.boot_id = b.encoder_boot_id;
    for (size_t i = 0; i < 3; ++i) e.theta_counts[i] = core::units::counts_from_bam(b.joints[i]);
  }
  for (size_t k = 0; k < extra.n_encoders; ++k) encoders[n_enc++] = extra.encoders[k];
  size_t n_poses = 0;
  if (b.camera_on && t_us >= b.next_frame_us) {
    b.next_frame_us = t_us + b.camera_period_us;
    msg::PoseMeasurement& p = poses[n_poses++];
    p = msg::PoseMeasurement{};
    const core::PoseFx c = b.st.out.commanded;
    p.utime = t_us - b.capture_delay_us;
    p.seq = ++b.pose_seq;
    p.x_nm = core::sat_i32(c.x_nm + b.bias_x_nm);
    p.y_nm = core::sat_i32(c.y_nm + b.bias_y_nm);
    p.phi_nrad = core::add_sat_i32(core::units::nrad_from_bam_sat(c.phi_bam), b.bias_phi_nrad);
    p.sigma_x_nm = p.sigma_y_nm = b.sigma_nm;
    p.markers = 3;
    p.status = msg::PoseMeasurement::STATUS_OK;
    p.processing_us = b.processing_us;
  }
  for (size_t k = 0; k < extra.n_poses; ++k) poses[n_poses++] = extra.poses[k];
  core::TickMessages in = extra;
  in.encoders = encoders;
  in.n_encoders = n_enc;
  in.poses = poses;
  in.n_poses = n_poses;
  const core::ServiceOutputs o = core::service_tick(b.st, b.cfg, t_us, in);
  if (o.has_servo && o.servo.enabled != 0) {
    for (size_t i = 0; i < 3; ++i) {
      const core::Bam32 sp = core::units::bam_from_counts_wrapping(o.servo.theta_counts[i]);
      const int64_t d = core::bam_diff(sp, b.joints[i]);
      const int64_t step = d < 0 ? -d : d;
      if (step > b.max_step_bam) b.max_step_bam = step;
      b.joints[i] = sp;
    }
  }
  return o;
}

}  // namespace rrr::golden
