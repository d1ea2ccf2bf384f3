// Typed LCM inboxes that decode raw buffers themselves, so that a message that does not decode
// (truncated, random bytes, wrong fingerprint, another type) is dropped and counted instead of
// printed by the library. Messages wait in the inbox until the node takes them at its tick.
#pragma once

#include <cstdint>
#include <deque>
#include <iterator>
#include <string>

#include <lcm/lcm-cpp.hpp>

namespace rrr::runtime {

// When a message was published, in the publisher's clock. Lockstep delivers a message to a node
// only at a tick after that, so that the order of packets between processes cannot change a
// result. Most types are stamped at publication; a type whose utime means something else
// (a measurement's capture stamp) supplies its own.
template <class Msg>
int64_t published_at(const Msg& m) {
  return m.utime;
}

// LCM queues what its receive thread has read until handle() dispatches it, 30 messages a
// subscription by default, and drops the NEWEST beyond that: after a scheduling stall of 15 ms
// a 2 kHz stream would lose the very messages a node wants. This bound (2 s at 2 kHz) makes
// the inbox, which drops the oldest and counts them, the only place where anything is dropped.
inline constexpr int kLcmQueueMessages = 4096;

template <class Msg, int64_t (*Stamp)(const Msg&) = published_at<Msg>>
class Inbox {
 public:
  Inbox(lcm::LCM& lcm, const std::string& channel, std::size_t capacity = 256)
      : lcm_(lcm), capacity_(capacity) {
    sub_ = lcm.subscribe(channel, &Inbox::on_raw, this);
    sub_->setQueueCapacity(kLcmQueueMessages);
  }
  // Unsubscribes: an inbox that goes away before its LCM (a move driver per move) must not be
  // called for the next message.
  ~Inbox() {
    if (sub_ != nullptr) lcm_.unsubscribe(sub_);
  }
  Inbox(const Inbox&) = delete;
  Inbox& operator=(const Inbox&) = delete;

  // Calls f(msg) for every waiting message stamped before t_us, oldest first, and removes it.
  // Later messages stay (lockstep: a node sees only what was published in earlier ticks).
  template <class F>
  void take_before(int64_t t_us, F&& f) {
    while (!q_.empty() && Stamp(q_.front()) < t_us) {
      Msg m = std::move(q_.front());
      q_.pop_front();
      f(m);
    }
  }
  // Every waiting message regardless of stamp (real-clock mode).
  template <class F>
  void take_all(F&& f) {
    while (!q_.empty()) {
      Msg m = std::move(q_.front());
      q_.pop_front();
      f(m);
    }
  }

  uint64_t received() const { return received_; }
  uint64_t undecodable() const { return undecodable_; }
  uint64_t overflowed() const { return overflowed_; }
  std::size_t waiting() const { return q_.size(); }

 private:
  void on_raw(const lcm::ReceiveBuffer* rbuf, const std::string&) {
    Msg m;
    const int n = m.decode(rbuf->data, 0, static_cast<int>(rbuf->data_size));
    if (n < 0 || static_cast<uint32_t>(n) != rbuf->data_size) {
      ++undecodable_;
      return;
    }
    ++received_;
    // Keep order by publication stamp: a late, older message is inserted where it belongs
    // (the consumer still refuses it by sequence and age).
    auto it = q_.end();
    while (it != q_.begin() && Stamp(*std::prev(it)) > Stamp(m)) --it;
    q_.insert(it, std::move(m));
    if (q_.size() > capacity_) {
      q_.pop_front();
      ++overflowed_;
    }
  }

  lcm::LCM& lcm_;
  lcm::Subscription* sub_ = nullptr;
  std::size_t capacity_;
  std::deque<Msg> q_;
  uint64_t received_ = 0, undecodable_ = 0, overflowed_ = 0;
};

}  // namespace rrr::runtime
