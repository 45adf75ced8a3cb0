// The few board services the example needs: text out, exit, a free-running tick counter.
// Text and exit go through Arm semihosting (BKPT 0xAB), which qemu-system-arm implements with
// -semihosting-config enable=on; on a real board without a debugger attached a BKPT faults, so a product
// would replace these three functions (UART, reset, a hardware timer). The core never calls them.
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::board {

inline std::uint32_t semihost(std::uint32_t op, const void* arg) {
  register std::uint32_t r0 __asm("r0") = op;
  register const void* r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

inline void write(const char* text) { semihost(0x04U, text); }  // SYS_WRITE0

// SYS_EXIT: ADP_Stopped_ApplicationExit (qemu exits 0) or ADP_Stopped_RunTimeError (qemu exits 1).
[[noreturn]] inline void exit(int rc) {
  const std::uintptr_t reason = rc == 0 ? 0x20026U : 0x20023U;
  semihost(0x18U, reinterpret_cast<const void*>(reason));
  for (;;) {
  }
}

// CMSDK APB timer 0 of the MPS2 (a 32-bit down-counter on the 25 MHz peripheral clock), free running.
struct CmsdkTimer {
  volatile std::uint32_t ctrl;
  volatile std::uint32_t value;
  volatile std::uint32_t reload;
  volatile std::uint32_t intstatus;
};
inline CmsdkTimer& timer0() { return *reinterpret_cast<CmsdkTimer*>(0x40000000U); }
inline void ticks_start() {
  timer0().ctrl = 0U;
  timer0().reload = 0xFFFFFFFFU;
  timer0().value = 0xFFFFFFFFU;
  timer0().ctrl = 1U;  // enable, no interrupt
}
// Ticks elapsed since ticks_start() (the counter counts down).
inline std::uint32_t ticks() { return 0xFFFFFFFFU - timer0().value; }

// Instructions per timer tick (x 1000) from a loop of exactly 2 instructions per iteration (with qemu's
// -icount shift=0: 1 ns of virtual time per instruction, so 40 per tick of the 25 MHz timer).
inline std::uint32_t calibrate_milli() {
  constexpr std::uint32_t kIterations = 1000000;
  ticks_start();
  const std::uint32_t t0 = ticks();
  std::uint32_t n = kIterations;
  __asm volatile(
      "1: subs %0, %0, #1\n\t"
      "bne 1b"
      : "+r"(n)::"cc");
  const std::uint32_t dt = ticks() - t0;
  return dt == 0U ? 0U : static_cast<std::uint32_t>(2ULL * kIterations * 1000U / dt);
}

// Number formatting without printf (newlib's printf family can pull in malloc).
class Line {
 public:
  Line& str(const char* s) {
    while (*s != '\0' && n_ + 1U < sizeof(buf_)) buf_[n_++] = *s++;
    return *this;
  }
  Line& dec(std::uint64_t v) {
    char tmp[21];
    std::size_t k = 0;
    do {
      tmp[k++] = static_cast<char>('0' + static_cast<int>(v % 10U));
      v /= 10U;
    } while (v != 0U);
    while (k > 0U && n_ + 1U < sizeof(buf_)) buf_[n_++] = tmp[--k];
    return *this;
  }
  Line& hex(std::uint64_t v) {
    str("0x");
    for (int shift = 60; shift >= 0; shift -= 4) {
      const unsigned nib = static_cast<unsigned>(v >> static_cast<unsigned>(shift)) & 0xFU;
      const char c = static_cast<char>(nib < 10U ? '0' + static_cast<int>(nib) : 'a' + static_cast<int>(nib - 10U));
      if (n_ + 1U < sizeof(buf_)) buf_[n_++] = c;
    }
    return *this;
  }
  void print() {
    buf_[n_] = '\0';
    write(buf_);
    n_ = 0;
  }

 private:
  char buf_[160] = {};
  std::size_t n_ = 0;
};

}  // namespace driftwatch::board
