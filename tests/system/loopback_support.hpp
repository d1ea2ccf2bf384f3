// What the loopback tests share: the real processes spawned (posix_spawn, no shell) inside the
// private network namespace the test runs in, and a check that it is private.
#pragma once

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "rrr/system/move_driver.hpp"
#include "rrr/system/world.hpp"
#include "rrr_msgs/move_request_t.hpp"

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
