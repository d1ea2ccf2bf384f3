// Cortex-M4 start-up for the STM32F405 images (golden scenarios and firmware): vector table,
// .data/.bss set-up, static constructors, main. No libc start files, no heap. The board file
// defines the SysTick and USART handlers; an image that does not (the golden one) gets the fault
// handler there, as for every other exception.
// A fault under the emulator is reported over semihosting and ends QEMU with status 3; on
// silicon (no debugger need be attached, where a semihosting call would itself fault) the core
// stops with interrupts off, so no setpoint leaves it and the drives hold on their own time-out.
#include <cstdint>

#include "semihosting.hpp"
#include "stm32f405.hpp"

extern "C" {
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int main();
[[noreturn]] void Reset_Handler();
[[noreturn]] void Fault_Handler();
void Default_Handler();
void SysTick_Handler() __attribute__((weak, alias("Default_Handler")));
void USART1_IRQHandler() __attribute__((weak, alias("Default_Handler")));  // IRQ 37
void USART2_IRQHandler() __attribute__((weak, alias("Default_Handler")));  // IRQ 38
}

extern "C" [[noreturn]] void Reset_Handler() {
  const uint32_t* src = &_sidata;
  for (uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0;
  // Paint the stack below the current frame so the high-water mark can be measured afterwards.
  uint32_t* sp = nullptr;
  asm volatile("mov %0, sp" : "=r"(sp));
  for (uint32_t* p = &_sstack; p < sp - 16; ++p) *p = 0xDEADBEEFu;
  for (auto** f = __init_array_start; f < __init_array_end; ++f) (**f)();
  const int rc = main();
  if (rrr::mcu::f405::emulated()) {
    const uint32_t* low = &_sstack;
    while (low < &_estack && *low == 0xDEADBEEFu) ++low;
    rrr::mcu::report_stack_use(static_cast<unsigned>(reinterpret_cast<uintptr_t>(&_estack) -
                                                     reinterpret_cast<uintptr_t>(low)),
                               static_cast<unsigned>(reinterpret_cast<uintptr_t>(&_estack) -
                                                     reinterpret_cast<uintptr_t>(&_sstack)));
    rrr::mcu::semihost_exit(rc);
  }
  for (;;) asm volatile("cpsid i\n wfi" ::: "memory");
}

extern "C" [[noreturn]] void Fault_Handler() {
  if (rrr::mcu::f405::emulated()) {
    rrr::mcu::semihost_write0("FAULT: hard fault or unexpected exception\n");
    rrr::mcu::semihost_exit(3);
  }
  for (;;) asm volatile("cpsid i\n wfi" ::: "memory");
}

extern "C" void Default_Handler() { Fault_Handler(); }

using Vector = void (*)();
// Initial stack pointer, reset, NMI .. PendSV to the fault handler, SysTick, then the F405's 82
// interrupts (IRQ 0, WWDG, .. 81, FPU): USART1 (IRQ 37) and USART2 (IRQ 38), the rest faults.
__attribute__((section(".isr_vector"), used)) const Vector kVectors[16 + 82] = {
    reinterpret_cast<Vector>(&_estack), Reset_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, nullptr, nullptr, nullptr, nullptr, Fault_Handler, Fault_Handler,
    nullptr, Fault_Handler, SysTick_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, USART1_IRQHandler,
    USART2_IRQHandler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    Fault_Handler, Fault_Handler,
};
