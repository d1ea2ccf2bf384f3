#include "rrr/system/move_driver.hpp"

#include <utility>

namespace rrr::system {

MoveDriver::MoveDriver(lcm::LCM& lcm, MoveJob job, MoveClient::Progress progress)
    : truth_(lcm, job), client_(lcm, std::move(job), std::move(progress)) {}

void MoveDriver::tick(int64_t t_us) {
  if (done()) return;
  // The truth first: at the tick the end arrives, the pose it records is the one the end saw.
  truth_.tick(t_us);
  client_.tick(t_us);
  if (!done()) return;
  // Once, at the end: the trajectory may hold thousands of samples.
  truth_.stop();
  result_ = client_.result();
  static_cast<TruthOfMove&>(result_) = truth_.record();
}

}  // namespace rrr::system
