// The line rates a serial line to the firmware can be opened at: those termios has a constant
// for, from 9600 to the STM32F405 firmware's 4 Mbaud. open_tty() and the site file ask this list.
#pragma once

#include <array>

namespace rrr::bridge {

inline constexpr std::array<int, 14> kBaudRates{9600,   19200,   38400,   57600,   115200,  230400,  460800,
                                                500000, 921600, 1000000, 1500000, 2000000, 3000000, 4000000};

}  // namespace rrr::bridge
