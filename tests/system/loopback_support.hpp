// What the loopback tests share: the real processes spawned (posix_spawn, no shell) inside the
// private network namespace the test runs in, and a check that it is private.
#pragma once

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include <lcm/lcm-cpp.hpp>

#include "rrr/system/move_driver.hpp"
#include "rrr/system/world.hpp"
#include "rrr/runtime/channels.hpp"
#include "rrr_msgs/camera_scene_t.hpp"
#include "rrr_msgs/controller_status_t.hpp"
#include "rrr_msgs/move_request_t.hpp"
#include "rrr_msgs/pose_measurement_t.hpp"
#include "rrr_msgs/servo_setpoint_t.hpp"
#include "rrr_msgs/stage_truth_t.hpp"

extern char** environ;

namespace rrr::system::loopback {

inline const char* kUrl = "udpm://239.255.76.67:7667?ttl=0";

// Refuses to run outside a private namespace: the test must never send on a real network.
inline bool in_private_netns() {
  std::ifstream f("/proc/net/dev");
  std::string line;
  int n = 0;
  bool lo = false;
  while (std::getline(f, line)) {
    if (line.find(':') == std::string::npos) continue;
    ++n;
    if (line.find("lo:") != std::string::npos) lo = true;
  }
  return n == 1 && lo;
}

// Decodes a whole message; false if the bytes are not exactly one `Msg`.
template <class Msg>
bool decode(const lcm::ReceiveBuffer* rb, Msg& m) {
  return m.decode(rb->data, 0, static_cast<int>(rb->data_size)) == static_cast<int>(rb->data_size);
}

// Everything the test sees on the bus.
struct Watch {
  rrr_msgs::controller_status_t status{};
  std::vector<rrr_msgs::controller_status_t> statuses;
  std::vector<rrr_msgs::servo_setpoint_t> servo;
  std::vector<rrr_msgs::pose_measurement_t> poses;      // on RRR_POSE, as the controller gets them
  std::map<int64_t, rrr_msgs::camera_scene_t> scenes;   // true pose of each frame, by exposure time
  rrr_msgs::stage_truth_t truth{};
  void on_status(const lcm::ReceiveBuffer* rb, const std::string&) {
    if (decode(rb, status)) statuses.push_back(status);
  }
  void on_servo(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::servo_setpoint_t m;
    if (decode(rb, m)) servo.push_back(m);
  }
  void on_pose(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::pose_measurement_t m;
    if (decode(rb, m)) poses.push_back(m);
  }
  void on_scene(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::camera_scene_t m;
    if (decode(rb, m)) scenes[m.utime] = m;
  }
  void on_truth(const lcm::ReceiveBuffer* rb, const std::string&) {
    rrr_msgs::stage_truth_t m;
    if (decode(rb, m)) truth = m;
  }
  explicit Watch(lcm::LCM& lcm) : lcm_(lcm) {
    subs_ = {lcm.subscribe(channels::kStatus, &Watch::on_status, this),
             lcm.subscribe(channels::kServo, &Watch::on_servo, this),
             lcm.subscribe(channels::kPose, &Watch::on_pose, this),
             lcm.subscribe(channels::kSimScene, &Watch::on_scene, this),
             lcm.subscribe(channels::kSimTruth, &Watch::on_truth, this)};
  }
  ~Watch() {
    for (lcm::Subscription* s : subs_) lcm_.unsubscribe(s);
  }
  Watch(const Watch&) = delete;
  Watch& operator=(const Watch&) = delete;

 private:
  lcm::LCM& lcm_;
  std::vector<lcm::Subscription*> subs_;
};

// Largest change of any joint setpoint from one servo sample to the next, encoder counts.
inline int64_t max_setpoint_step(const std::vector<rrr_msgs::servo_setpoint_t>& servo) {
  int64_t m = 0;
  for (size_t k = 1; k < servo.size(); ++k) {
    for (int i = 0; i < 3; ++i) {
      m = std::max<int64_t>(m, std::llabs(static_cast<int64_t>(servo[k].theta_counts[i]) - servo[k - 1].theta_counts[i]));
    }
  }
  return m;
}

struct Proc {
  pid_t pid = -1;
};

inline Proc spawn(const std::vector<std::string>& args) {
  std::vector<std::string> a = args;
  std::vector<char*> argv;
  for (auto& s : a) argv.push_back(s.data());
  argv.push_back(nullptr);
  Proc p;
  if (posix_spawn(&p.pid, argv[0], nullptr, nullptr, argv.data(), environ) != 0) p.pid = -1;
  return p;
}

inline int wait_exit(Proc& p, int timeout_ms) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (std::chrono::steady_clock::now() < until) {
    int st = 0;
    const pid_t r = waitpid(p.pid, &st, WNOHANG);
    if (r == p.pid) {
      p.pid = -1;
      return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  kill(p.pid, SIGKILL);
  waitpid(p.pid, nullptr, 0);
  p.pid = -1;
  return -1;
}

struct Processes {
  std::vector<Proc> procs;
  Processes(const std::vector<std::string>& stage, const std::vector<std::string>& vision,
            const std::vector<std::string>& controller) {
    for (const auto* args : {&stage, &vision, &controller}) procs.push_back(spawn(*args));
  }
  ~Processes() {
    for (auto& p : procs) {
      if (p.pid > 0) {
        kill(p.pid, SIGTERM);
        wait_exit(p, 3000);
      }
    }
  }
};

inline std::vector<std::string> args(const char* bin, const std::vector<std::string>& more) {
  std::vector<std::string> a = {bin, "--lcm-url", kUrl};
  a.insert(a.end(), more.begin(), more.end());
  return a;
}

inline MoveJob job_to(double x, double y) {
  MoveJob job;
  job.target = Pose{x, y, 0};
  job.model = load_model("modified-1");
  job.controller = rrr_msgs::move_request_t::CONTROLLER_FUZZY_PI;
  job.trajectory_period_us = 0;
  return job;
}

}  // namespace rrr::system::loopback
