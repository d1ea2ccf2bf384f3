# The firmware on the host's side: QEMU running rrr_mcu_firmware.elf with its USART1 on a socket
# (QemuProcess), and the framed serial line to it (SerialLink). Host code: std and exceptions.
add_library(rrr_firmware_link src/qemu.cpp src/serial_link.cpp)
add_library(rrr::firmware_link ALIAS rrr_firmware_link)
target_include_directories(rrr_firmware_link PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_firmware_link PUBLIC rrr::wire)
rrr_strict(rrr_firmware_link)
