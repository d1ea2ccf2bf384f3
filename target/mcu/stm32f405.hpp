// STM32F405 registers the firmware uses (RM0090), by address: the board file and the start-up
// code include this, nothing else does.
#pragma once

#include <cstdint>

namespace rrr::mcu::f405 {

template <uintptr_t Addr>
struct Reg {
  static volatile uint32_t& ref() noexcept { return *reinterpret_cast<volatile uint32_t*>(Addr); }
};

// ---- RCC, FLASH, PWR --------------------------------------------------------------------
constexpr uintptr_t kRcc = 0x40023800u;
using RccCr = Reg<kRcc + 0x00>;
using RccPllCfgr = Reg<kRcc + 0x04>;
using RccCfgr = Reg<kRcc + 0x08>;
using RccAhb1Enr = Reg<kRcc + 0x30>;
using RccApb1Enr = Reg<kRcc + 0x40>;
using RccApb2Enr = Reg<kRcc + 0x44>;
constexpr uint32_t kCrHsiOn = 1u << 0, kCrHsiRdy = 1u << 1, kCrHseOn = 1u << 16, kCrHseRdy = 1u << 17;
constexpr uint32_t kCrPllOn = 1u << 24, kCrPllRdy = 1u << 25;
constexpr uint32_t kPllSrcHse = 1u << 22;
constexpr uint32_t kCfgrSwMask = 3u << 0, kCfgrSwPll = 2u << 0, kCfgrSwsMask = 3u << 2, kCfgrSwsPll = 2u << 2;
constexpr uint32_t kCfgrPpre1Div4 = 5u << 10, kCfgrPpre2Div2 = 4u << 13, kCfgrPpreMask = 0x3Fu << 10;
constexpr uint32_t kAhb1GpioA = 1u << 0, kAhb1GpioB = 1u << 1;
constexpr uint32_t kApb1Tim2 = 1u << 0, kApb1Usart2 = 1u << 17, kApb1Pwr = 1u << 28;
constexpr uint32_t kApb2Usart1 = 1u << 4;

using FlashAcr = Reg<0x40023C00u>;
constexpr uint32_t kAcrLatency5 = 5u, kAcrLatencyMask = 7u, kAcrPrften = 1u << 8, kAcrIcen = 1u << 9,
                   kAcrDcen = 1u << 10;
using PwrCr = Reg<0x40007000u>;
constexpr uint32_t kPwrVos = 1u << 14;  // regulator scale 1: needed for 168 MHz

// QEMU 7.2 does not model RCC: its registers read 0. Silicon resets RCC_CR to HSION | HSIRDY
// (and the HSI trim), so a 0 can only be the emulator.
inline bool emulated() noexcept { return RccCr::ref() == 0; }

// ---- GPIO ---------------------------------------------------------------------------------
constexpr uintptr_t kGpioA = 0x40020000u, kGpioB = 0x40020400u;
template <uintptr_t Port>
struct Gpio {
  using Moder = Reg<Port + 0x00>;
  using Ospeedr = Reg<Port + 0x08>;
  using Pupdr = Reg<Port + 0x0C>;
  using Afrl = Reg<Port + 0x20>;
  using Afrh = Reg<Port + 0x24>;
};

// ---- USART (USART1 on APB2, USART2 on APB1) -----------------------------------------------
constexpr uintptr_t kUsart1 = 0x40011000u, kUsart2 = 0x40004400u;
template <uintptr_t Base>
struct Usart {
  using Sr = Reg<Base + 0x00>;
  using Dr = Reg<Base + 0x04>;
  using Brr = Reg<Base + 0x08>;
  using Cr1 = Reg<Base + 0x0C>;
  using Cr2 = Reg<Base + 0x10>;
  using Cr3 = Reg<Base + 0x14>;
};
constexpr uint32_t kSrOre = 1u << 3, kSrRxne = 1u << 5, kSrTxe = 1u << 7;
constexpr uint32_t kCr1Re = 1u << 2, kCr1Te = 1u << 3, kCr1Rxneie = 1u << 5, kCr1Txeie = 1u << 7,
                   kCr1Ue = 1u << 13;
constexpr uint32_t kUsart1Irq = 37, kUsart2Irq = 38;

// ---- TIM2: 32-bit, APB1 timer clock ---------------------------------------------------------
constexpr uintptr_t kTim2 = 0x40000000u;
using Tim2Cr1 = Reg<kTim2 + 0x00>;
using Tim2Egr = Reg<kTim2 + 0x14>;
using Tim2Cnt = Reg<kTim2 + 0x24>;
using Tim2Psc = Reg<kTim2 + 0x28>;
using Tim2Arr = Reg<kTim2 + 0x2C>;
constexpr uint32_t kTimCen = 1u << 0, kTimUg = 1u << 0;

// ---- Cortex-M4 core: SysTick, SCB, NVIC -----------------------------------------------------
using SysTickCsr = Reg<0xE000E010u>;
using SysTickRvr = Reg<0xE000E014u>;
using SysTickCvr = Reg<0xE000E018u>;
constexpr uint32_t kSysTickEnable = 1u << 0, kSysTickInt = 1u << 1, kSysTickCoreClock = 1u << 2;
constexpr uint32_t kSysTickMax = 0x00FFFFFFu;  // 24-bit reload
using Icsr = Reg<0xE000ED04u>;
constexpr uint32_t kIcsrPendStClr = 1u << 25;
inline volatile uint32_t& nvic_iser(uint32_t irq) noexcept {
  return *reinterpret_cast<volatile uint32_t*>(0xE000E100u + 4u * (irq / 32u));
}
inline volatile uint32_t& nvic_icpr(uint32_t irq) noexcept {
  return *reinterpret_cast<volatile uint32_t*>(0xE000E280u + 4u * (irq / 32u));
}

}  // namespace rrr::mcu::f405
