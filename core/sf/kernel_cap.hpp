// Which vector kernels the full-overlap estimator may use on this CPU.
//
// The estimator picks, per run of increments, the cheapest kernel that is exact for the run's magnitudes
// (estimator.cpp): x86-64 AVX-512 IFMA, then AVX2, then the portable scalar code. Every kernel gives the same
// exact sums, so the cap changes only the cost. kBest (the default) takes what the CPU has; the lower caps
// let one machine run every kernel (tests/core/test_block_path.cpp does). Set it before estimators run: it
// is read on every run, not synchronised with them.
#pragma once

namespace driftwatch::sf {

enum class KernelCap : unsigned char {
  kScalar,  // portable code only (what every non-x86 target runs)
  kAvx2,    // at most AVX2
  kBest,    // the best the CPU supports
};

void set_kernel_cap(KernelCap cap) noexcept;
KernelCap kernel_cap() noexcept;

}  // namespace driftwatch::sf
