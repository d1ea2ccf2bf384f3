// QemuProcess and QemuOptions under the name the serial bridge includes (rrr/firmware_link/qemu.hpp).
#pragma once
#include "rrr/firmware_link/qemu.hpp"  // IWYU pragma: export
