// The board layer (board.hpp) for the STM32F405 (Cortex-M4F, 168 MHz, 1 MiB flash, 128 KiB SRAM).
// Reference board: Olimex STM32-H405 (8 MHz crystal). The same image runs in QEMU 7.2 as
// `-M netduinoplus2` (its STM32F405 model), which it tells from silicon at start: QEMU does not
// model RCC, whose registers read 0 there (silicon resets RCC_CR to HSION | HSIRDY).
//
// Silicon:
//   clock   HSE 8 MHz -> PLL (M 8, N 336, P 2, Q 7) -> 168 MHz SYSCLK, AHB 168, APB1 42 (timers
//           84), APB2 84 MHz; 5 flash wait states with prefetch and caches; every ready bit waited
//           for with a time-out. No crystal: the PLL from the 16 MHz HSI (M 16), same rates. No
//           PLL lock: 16 MHz from the HSI, prescalers 1, and every rate below follows.
//   serial  USART1 on PB6 (TX) / PB7 (RX), alternate function 7, 8N1 at 4 Mbaud; received bytes by
//           the RXNE interrupt into a ring, sent from a ring by the TXE interrupt.
//   diag    USART2 on PA2 (TX), 115,200 baud, from a ring by its TXE interrupt ('#' lines; a
//           semihosting call without a debugger attached would fault).
//   boot    the boot record in flash sector 11 (rrr/shell/boot_config.hpp).
// QEMU (netduinoplus2): no clock set-up (RCC, FLASH, PWR and GPIO are not modelled); TXE always
//   reads 1 and a write to DR goes straight out, so the transmit ring drains at once and its
//   interrupt is never needed; the timers count at a fixed 1 GHz whatever the prescalers, so TIM2
//   counts instructions under -icount shift=0; diagnostics and the boot configuration through
//   semihosting; the first -serial is USART1.
// Both: SysTick at the servo period wakes the loop; TIM2 (32-bit, free running) is the clock and
//   the cost counter, extended to 64 bits here.
#include <cstddef>
#include <cstdint>

#include "board.hpp"
#include "semihosting.hpp"
#include "stm32f405.hpp"

extern "C" {
extern uint32_t _sstack, _estack;
extern const uint8_t _boot_record[];
void SysTick_Handler();
void USART1_IRQHandler();
void USART2_IRQHandler();
}

namespace rrr::board {
namespace {

using namespace rrr::mcu::f405;
using Line1 = Usart<kUsart1>;
using Line2 = Usart<kUsart2>;

// 4 Mbaud: the worst tick of the experiment move (239 B out on the real clock) in 1 ms with 40 %
// to spare (3 Mbaud would leave 20 %); an exact divider of the 84 MHz APB2 clock (BRR 21), and a
// rate that FT232H-based 3.3 V adapters run (12 MHz / 3).
constexpr uint32_t kBaud = 4000000u;
constexpr uint32_t kDiagBaud = 115200u;

// ---- interrupt masking ---------------------------------------------------------------------
inline uint32_t irq_save() noexcept {
  uint32_t primask = 0;
  asm volatile("mrs %0, primask\n cpsid i" : "=r"(primask)::"memory");
  return primask;
}
inline void irq_restore(uint32_t primask) noexcept { asm volatile("msr primask, %0" ::"r"(primask) : "memory"); }

// A counter an interrupt adds to, read and cleared with interrupts masked.
template <class T>
uint32_t take_masked(T& counter) noexcept {
  const uint32_t primask = irq_save();
  const uint32_t c = counter;
  counter = 0;
  irq_restore(primask);
  return c;
}

// ---- what init found ------------------------------------------------------------------------
bool g_emulated = false;
uint32_t g_sysclk_hz = 168000000u;     // SysTick counts this (CLKSOURCE = processor clock)
uint32_t g_apb1_hz = 42000000u, g_apb2_hz = 84000000u;
uint32_t g_timer_ticks_per_us = 84;    // TIM2's count rate (QEMU: 1000)
const char* g_clock = "";

// ---- clock tree (silicon only) ----------------------------------------------------------------
// A ready bit within `loops` reads of its register (each read at least a few cycles of the
// 16 MHz HSI: 1,000,000 reads are well over the crystal's 2 ms start-up).
template <class R>
bool wait_bits(uint32_t mask, uint32_t value, uint32_t loops) noexcept {
  for (uint32_t k = 0; k < loops; ++k) {
    if ((R::ref() & mask) == value) return true;
  }
  return false;
}

void clock_init() noexcept {
  constexpr uint32_t kLoops = 1000000u;
  RccApb1Enr::ref() = RccApb1Enr::ref() | kApb1Pwr;
  PwrCr::ref() = PwrCr::ref() | kPwrVos;
  RccCr::ref() = RccCr::ref() | kCrHseOn;
  const bool hse = wait_bits<RccCr>(kCrHseRdy, kCrHseRdy, kLoops);
  // 168 MHz = src / M * N / P, with src / M = 1 MHz (the PLL's input wants 1-2 MHz), N 336, P 2;
  // Q 7 gives USB's 48 MHz.
  const uint32_t m = hse ? 8u : 16u;
  if (!hse) RccCr::ref() = RccCr::ref() & ~kCrHseOn;
  RccPllCfgr::ref() = m | (336u << 6) | (0u << 16) | (hse ? kPllSrcHse : 0u) | (7u << 24);
  // Wait states first, then the bus prescalers, then the switch (RM0090, 3.5.1).
  FlashAcr::ref() = kAcrLatency5 | kAcrPrften | kAcrIcen | kAcrDcen;
  const bool latency = wait_bits<FlashAcr>(kAcrLatencyMask, kAcrLatency5, kLoops);
  RccCfgr::ref() = (RccCfgr::ref() & ~kCfgrPpreMask) | kCfgrPpre1Div4 | kCfgrPpre2Div2;
  RccCr::ref() = RccCr::ref() | kCrPllOn;
  bool pll = latency && wait_bits<RccCr>(kCrPllRdy, kCrPllRdy, kLoops);
  if (pll) {
    RccCfgr::ref() = (RccCfgr::ref() & ~kCfgrSwMask) | kCfgrSwPll;
    pll = wait_bits<RccCfgr>(kCfgrSwsMask, kCfgrSwsPll, kLoops);
  }
  if (pll) {
    g_sysclk_hz = 168000000u;
    g_apb1_hz = 42000000u;
    g_apb2_hz = 84000000u;
    g_timer_ticks_per_us = 84;  // APB1 prescaler 4: its timers run at twice APB1
    g_clock = hse ? "168 MHz from the 8 MHz crystal (HSE, PLL)" : "168 MHz from the HSI (no crystal found; PLL)";
    return;
  }
  // No PLL: back to the HSI at 16 MHz, every bus undivided.
  RccCfgr::ref() = RccCfgr::ref() & ~(kCfgrSwMask | kCfgrPpreMask);
  RccCr::ref() = RccCr::ref() & ~kCrPllOn;
  g_sysclk_hz = 16000000u;
  g_apb1_hz = g_apb2_hz = 16000000u;
  g_timer_ticks_per_us = 16;
  g_clock = "16 MHz from the HSI (the PLL did not lock: no host link, a USART reaches 1 Mbaud at most "
            "from 16 MHz)";
}

// Pin `pin` of a port to alternate function `af` (push-pull, high speed, pull-up).
template <uintptr_t Port>
void pin_af(uint32_t pin, uint32_t af) noexcept {
  using G = Gpio<Port>;
  G::Moder::ref() = (G::Moder::ref() & ~(3u << (2 * pin))) | (2u << (2 * pin));
  G::Ospeedr::ref() = G::Ospeedr::ref() | (2u << (2 * pin));
  G::Pupdr::ref() = (G::Pupdr::ref() & ~(3u << (2 * pin))) | (1u << (2 * pin));
  if (pin < 8) {
    G::Afrl::ref() = (G::Afrl::ref() & ~(0xFu << (4 * pin))) | (af << (4 * pin));
  } else {
    G::Afrh::ref() = (G::Afrh::ref() & ~(0xFu << (4 * (pin - 8)))) | (af << (4 * (pin - 8)));
  }
}

// ---- rings ----------------------------------------------------------------------------------
template <uint32_t Size>  // a power of two
struct Ring {
  uint8_t buf[Size];
  volatile uint32_t head = 0;  // written by the producer
  volatile uint32_t tail = 0;  // written by the consumer
  uint32_t used() const noexcept { return head - tail; }
};

// Receive: a few frames of the largest kind. Transmit: a tick's frames three times over.
Ring<1024> g_rx;
Ring<2048> g_tx;
Ring<1024> g_diag;
volatile uint32_t g_rx_overruns = 0;
volatile uint32_t g_rx_cost = 0;
volatile uint32_t g_rx_delimiters = 0;  // 0x00 bytes received: frames that may be complete
volatile bool g_servo_wake = false;      // SysTick: a servo tick may be due
uint32_t g_idle_cost = 0;                // the idle loop's own work since idle_cost_take

// One received byte from USART1 (status sr) into the receive ring. In the interrupt, or with
// interrupts masked. With the ring full the byte stays in DR and the receive interrupt is
// switched off: QEMU then keeps the rest in the host's socket (it offers the next byte only once
// DR is read); silicon overruns, and that is counted. serial_consume switches it back on.
inline bool rx_take(uint32_t sr) noexcept {
  const uint32_t head = g_rx.head;
  if (head - g_rx.tail >= sizeof g_rx.buf) {
    Line1::Cr1::ref() = Line1::Cr1::ref() & ~kCr1Rxneie;
    return false;
  }
  if ((sr & kSrOre) != 0) g_rx_overruns = g_rx_overruns + 1;  // cleared by the DR read below
  const uint8_t b = static_cast<uint8_t>(Line1::Dr::ref());
  g_rx.buf[head & (sizeof g_rx.buf - 1)] = b;
  g_rx.head = head + 1;
  if (b == 0) g_rx_delimiters = g_rx_delimiters + 1;
  return true;
}

// Everything USART1 holds, polled (interrupts masked by the caller).
void rx_drain() noexcept {
  for (uint32_t sr = Line1::Sr::ref(); (sr & (kSrRxne | kSrOre)) != 0; sr = Line1::Sr::ref()) {
    if (!rx_take(sr)) return;
  }
}

// Moves bytes from a transmit ring into its USART while the data register is empty, and keeps
// the TXE interrupt on while bytes remain. In the interrupt, or with interrupts masked.
template <class U, uint32_t Size>
void tx_pump(Ring<Size>& r) noexcept {
  uint32_t tail = r.tail;
  while (tail != r.head && (U::Sr::ref() & kSrTxe) != 0) U::Dr::ref() = r.buf[tail++ & (Size - 1)];
  r.tail = tail;
  const uint32_t cr1 = U::Cr1::ref();
  const uint32_t want = tail != r.head ? (cr1 | kCr1Txeie) : (cr1 & ~kCr1Txeie);
  if (want != cr1) U::Cr1::ref() = want;
}

// Up to n bytes to a USART: straight into its data register while the ring is empty and the
// register takes them (QEMU: always, so the ring is never used), the rest into the ring for the
// TXE interrupt; how many it took.
template <class U, uint32_t Size>
size_t tx_put(Ring<Size>& r, const uint8_t* p, size_t n) noexcept {
  const uint32_t primask = irq_save();
  size_t k = 0;
  if (r.head == r.tail) {
    while (k < n && (U::Sr::ref() & kSrTxe) != 0) U::Dr::ref() = p[k++];
  }
  uint32_t head = r.head;
  while (k < n && head - r.tail < Size) r.buf[head++ & (Size - 1)] = p[k++];
  r.head = head;
  tx_pump<U>(r);
  irq_restore(primask);
  return k;
}

// ---- clock: TIM2, free running, extended to 64 bits ----------------------------------------
uint32_t g_clock_last = 0;
uint64_t g_clock_high = 0;

// Timer counts since init. Called at least every servo period (the SysTick interrupt calls it
// too): at 1 GHz (QEMU) the 32-bit counter wraps every 4.3 s, at 84 MHz every 51 s.
uint64_t now_counts() noexcept {
  const uint32_t primask = irq_save();
  const uint32_t raw = Tim2Cnt::ref();
  if (raw < g_clock_last) g_clock_high += uint64_t{1} << 32;
  g_clock_last = raw;
  const uint64_t c = g_clock_high + raw;
  irq_restore(primask);
  return c;
}

// ---- servo tick: SysTick at the period; the count of due ticks from the clock ---------------
uint64_t g_tick_period_counts = 84000;
uint64_t g_next_tick_counts = UINT64_MAX;  // none before servo_timer_start

void systick_start(uint32_t period_cycles) noexcept {
  SysTickCsr::ref() = 0;
  SysTickRvr::ref() = period_cycles - 1;
  SysTickCvr::ref() = 0;  // any write: the counter reloads from RVR
  Icsr::ref() = kIcsrPendStClr;
  SysTickCsr::ref() = kSysTickEnable | kSysTickInt | kSysTickCoreClock;
}

void usart_init_line1() noexcept {
  Line1::Cr1::ref() = 0;
  Line1::Cr2::ref() = 0;
  Line1::Cr3::ref() = 0;
  Line1::Brr::ref() = (g_apb2_hz + kBaud / 2) / kBaud;  // oversampling by 16: BRR = f / baud
  Line1::Cr1::ref() = kCr1Ue | kCr1Te | kCr1Re | kCr1Rxneie;
  nvic_icpr(kUsart1Irq) = 1u << (kUsart1Irq % 32);
  nvic_iser(kUsart1Irq) = 1u << (kUsart1Irq % 32);
}

void usart_init_diag() noexcept {
  Line2::Cr1::ref() = 0;
  Line2::Brr::ref() = (g_apb1_hz + kDiagBaud / 2) / kDiagBaud;
  Line2::Cr1::ref() = kCr1Ue | kCr1Te;
  nvic_icpr(kUsart2Irq) = 1u << (kUsart2Irq % 32);
  nvic_iser(kUsart2Irq) = 1u << (kUsart2Irq % 32);
}

}  // namespace

void init() noexcept {
  g_emulated = emulated();
  if (g_emulated) {
    // netduinoplus2: SYSCLK 168 MHz for the core and SysTick; the timers at 1 GHz.
    g_timer_ticks_per_us = 1000;
    g_clock = "emulated STM32F405 (QEMU netduinoplus2): SysTick at 168 MHz, TIM2 at 1 GHz";
  } else {
    clock_init();
    RccAhb1Enr::ref() = RccAhb1Enr::ref() | kAhb1GpioA | kAhb1GpioB;
    const uint32_t settle = RccAhb1Enr::ref();  // the clock reaches the port two cycles after the write
    (void)settle;
    pin_af<kGpioB>(6, 7);     // USART1_TX
    pin_af<kGpioB>(7, 7);     // USART1_RX
    pin_af<kGpioA>(2, 7);     // USART2_TX (diagnostics)
  }
  RccApb2Enr::ref() = RccApb2Enr::ref() | kApb2Usart1;
  RccApb1Enr::ref() = RccApb1Enr::ref() | kApb1Tim2 | kApb1Usart2;
  const uint32_t settle = RccApb1Enr::ref();
  (void)settle;
  usart_init_line1();
  if (!g_emulated) usart_init_diag();
  Tim2Cr1::ref() = 0;
  Tim2Psc::ref() = 0;             // every timer clock: 84 MHz on silicon, 1 GHz in QEMU
  Tim2Arr::ref() = 0xFFFFFFFFu;
  Tim2Egr::ref() = kTimUg;        // load the prescaler, clear the counter
  Tim2Cr1::ref() = kTimCen;
  // SysTick starts with the servo tick (real clock only): in lockstep nothing reads the 64-bit
  // clock, and the cost counter's differences are 32-bit.
  asm volatile("cpsie i" ::: "memory");
}

const char* clock_summary() noexcept { return g_clock; }

// ---- boot configuration ---------------------------------------------------------------------
bool boot_config(shell::BootConfig& out, const char*& error) noexcept {
  if (!g_emulated) return shell::parse_boot_record(_boot_record, shell::kBootRecordSize, out, error);
  static char cmdline[256];
  struct {
    char* buf;
    int len;
  } block{cmdline, static_cast<int>(sizeof cmdline)};
  if (mcu::semihost_call(0x15, &block) != 0) {  // SYS_GET_CMDLINE
    error = "semihosting SYS_GET_CMDLINE failed (is -semihosting-config enable=on given?)";
    return false;
  }
  const size_t len = block.len >= 0 && static_cast<size_t>(block.len) < sizeof cmdline
                         ? static_cast<size_t>(block.len)
                         : sizeof cmdline - 1;
  return shell::parse_boot_cmdline(cmdline, len, out, error);
}

// ---- serial line ---------------------------------------------------------------------------
const uint8_t* serial_peek(size_t& n) noexcept {
  // Take what the USART holds now as well.
  const uint32_t primask = irq_save();
  rx_drain();
  irq_restore(primask);
  const uint32_t tail = g_rx.tail;
  const uint32_t used = g_rx.head - tail;
  const uint32_t at = tail & (sizeof g_rx.buf - 1);
  const uint32_t to_end = sizeof g_rx.buf - at;
  n = used < to_end ? used : to_end;
  return g_rx.buf + at;
}

void serial_consume(size_t n) noexcept {
  g_rx.tail = g_rx.tail + static_cast<uint32_t>(n);
  if (n > 0 && (Line1::Cr1::ref() & kCr1Rxneie) == 0) {  // a receive stopped by a full ring
    const uint32_t primask = irq_save();
    Line1::Cr1::ref() = Line1::Cr1::ref() | kCr1Rxneie;
    rx_drain();
    irq_restore(primask);
  }
}

size_t serial_write(const uint8_t* buf, size_t n) noexcept { return tx_put<Line1>(g_tx, buf, n); }

uint32_t serial_rx_overruns() noexcept { return g_rx_overruns; }

uint32_t serial_rx_delimiters() noexcept { return g_rx_delimiters; }

uint32_t serial_rx_waiting() noexcept { return g_rx.head - g_rx.tail; }

uint32_t serial_rx_cost_take() noexcept { return take_masked(g_rx_cost); }

uint32_t serial_baud() noexcept { return kBaud; }

// ---- servo tick and clock ------------------------------------------------------------------
void servo_timer_start(uint32_t period_us) noexcept {
  uint64_t cycles = uint64_t{period_us} * (g_sysclk_hz / 1000000u);
  if (cycles < 1000) cycles = 1000;
  if (cycles > kSysTickMax + 1u) cycles = kSysTickMax + 1u;
  const uint32_t primask = irq_save();
  g_tick_period_counts = uint64_t{period_us} * g_timer_ticks_per_us;
  g_next_tick_counts = now_counts() + g_tick_period_counts;
  systick_start(static_cast<uint32_t>(cycles));
  irq_restore(primask);
}

uint32_t servo_ticks_take() noexcept {
  const uint64_t now = now_counts();
  uint32_t n = 0;
  while (now >= g_next_tick_counts) {
    g_next_tick_counts += g_tick_period_counts;
    ++n;
  }
  return n;
}

int64_t now_us() noexcept { return static_cast<int64_t>(now_counts() / g_timer_ticks_per_us); }

uint32_t cost_counter() noexcept { return Tim2Cnt::ref(); }
uint32_t cost_counter_ns(uint32_t counter_delta) noexcept {
  return static_cast<uint32_t>(uint64_t{counter_delta} * 1000u / g_timer_ticks_per_us);
}

// ---- idle and diagnostics ------------------------------------------------------------------
void idle(uint32_t delimiters_seen, uint32_t waiting_limit) noexcept {
  // Masked, so that an interrupt between the check and the WFI still wakes it; the interrupt
  // runs when the mask is lifted. One turn per received byte: its instructions (from the wake to
  // the next sleep) are counted for the tick.
  const uint32_t primask = irq_save();
  uint32_t t = Tim2Cnt::ref();
  uint32_t cost = 0;
  while (g_rx_delimiters == delimiters_seen && g_rx.head - g_rx.tail < waiting_limit && !g_servo_wake) {
    cost += Tim2Cnt::ref() - t;  // up to the sleep (the sleep itself is not work)
    asm volatile("wfi" ::: "memory");
    irq_restore(primask);        // the interrupt that woke it runs here (and counts itself)
    (void)irq_save();
    t = Tim2Cnt::ref();
  }
  g_servo_wake = false;
  g_idle_cost = g_idle_cost + cost + (Tim2Cnt::ref() - t);
  irq_restore(primask);
}

uint32_t idle_cost_take() noexcept { return take_masked(g_idle_cost); }

void diag_write(const char* text) noexcept {
  if (g_emulated) {
    mcu::semihost_write0(text);
    return;
  }
  size_t n = 0;
  while (text[n] != '\0') ++n;
  (void)tx_put<Line2>(g_diag, reinterpret_cast<const uint8_t*>(text), n);  // a full ring drops the rest
}

uint32_t stack_high_water_bytes() noexcept {
  const uint32_t* low = &_sstack;
  while (low < &_estack && *low == 0xDEADBEEFu) ++low;
  return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(&_estack) - reinterpret_cast<uintptr_t>(low));
}

uint32_t stack_reserve_bytes() noexcept {
  return static_cast<uint32_t>(reinterpret_cast<uintptr_t>(&_estack) - reinterpret_cast<uintptr_t>(&_sstack));
}

[[noreturn]] void halt(int status) noexcept {
  if (g_emulated) mcu::semihost_exit(status);
  for (;;) asm volatile("cpsid i\n wfi" ::: "memory");
}

}  // namespace rrr::board

// ---- interrupt handlers (vector table in startup_stm32f405.cpp) -------------------------------
extern "C" void SysTick_Handler() {
  (void)rrr::board::now_counts();  // keeps the clock's wrap count current
  rrr::board::g_servo_wake = true;
}

// One byte an interrupt (the F405's USART has no FIFO; at 3 Mbaud a byte takes 3.3 us, hundreds
// of instructions): its cost, timer reads included, is counted for the tick that takes the byte.
extern "C" void USART1_IRQHandler() {
  using namespace rrr::board;
  const uint32_t c0 = Tim2Cnt::ref();
  const uint32_t sr = Line1::Sr::ref();
  if ((sr & (kSrRxne | kSrOre)) != 0) (void)rx_take(sr);
  if (g_tx.head != g_tx.tail && (sr & kSrTxe) != 0) tx_pump<Line1>(g_tx);
  g_rx_cost = g_rx_cost + (Tim2Cnt::ref() - c0);
}

extern "C" void USART2_IRQHandler() { rrr::board::tx_pump<rrr::board::Line2>(rrr::board::g_diag); }
