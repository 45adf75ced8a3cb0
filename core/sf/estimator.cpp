// Streaming structure-function estimator (see estimator.hpp for the contract, cost and limits).
#include "sf/estimator.hpp"
#include "sf/kernel_cap.hpp"

#include <cstring>

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(DRIFTWATCH_NO_AVX2)
#include <immintrin.h>
#endif

namespace driftwatch::sf {

namespace {
KernelCap g_kernel_cap = KernelCap::kBest;
}  // namespace

void set_kernel_cap(KernelCap cap) noexcept { g_kernel_cap = cap; }
KernelCap kernel_cap() noexcept { return g_kernel_cap; }

namespace {

constexpr std::uint32_t kMagic = 0x44574546U;  // "DWEF"
constexpr std::uint16_t kLayoutVersion = 1;
// Marks a missing angle point in a ring (angle input only; reserved, never a valid angle).
constexpr std::int64_t kMissingPoint = INT64_MIN;
// Largest |p| below which the whole difference table of order <= 4 cannot overflow int64:
// |d^N| <= 2^N max|p| <= 2^62.
constexpr std::uint64_t kSafeMagnitude = std::uint64_t{1} << 58U;

constexpr std::size_t align_up(std::size_t v, std::size_t a) { return (v + a - 1U) / a * a; }

// Largest divisor of m that does not exceed max(1, m / P); m / P itself when P divides m.
std::uint32_t decimation_for(std::uint32_t m, std::uint32_t p) {
  if (p == 0U) return 1U;
  const std::uint32_t target = m / p;
  if (target <= 1U) return 1U;
  for (std::uint32_t d = target; d > 1U; --d) {
    if (m % d == 0U) return d;
  }
  return 1U;
}

std::uint64_t fnv1a(std::uint64_t h, std::uint64_t v) {
  for (unsigned i = 0; i < 8U; ++i) {
    h ^= (v >> (8U * i)) & 0xFFU;
    h *= 1099511628211ULL;
  }
  return h;
}

std::uint64_t fingerprint(const Config& c) {
  std::uint64_t h = 14695981039346656037ULL;
  h = fnv1a(h, static_cast<std::uint64_t>(c.kind));
  h = fnv1a(h, c.max_order);
  h = fnv1a(h, c.overlap_p);
  h = fnv1a(h, c.live_window_points);
  h = fnv1a(h, c.m_count);
  for (std::size_t i = 0; i < c.m_count; ++i) h = fnv1a(h, c.m_list[i]);
  return h;
}

}  // namespace

struct Estimator::Header {
  std::uint32_t magic;
  std::uint16_t version;
  std::uint8_t kind;
  std::uint8_t has_live;
  std::uint64_t fingerprint;
  std::uint64_t total_bytes;
  std::uint32_t level_count;
  std::uint32_t ring_count;
  std::uint32_t max_order;
  std::uint32_t overlap_p;
  std::uint32_t live_window;
  std::uint32_t live_countdown;
  std::uint32_t levels_off;
  std::uint32_t rings_off;
  std::uint32_t acc_off;
  std::uint32_t points_off;
  std::uint32_t ring_levels_off;  // uint8 level indices grouped by ring
  std::uint32_t wide;             // sticky: some angle point had |x| >= 2^58 (checked subtractions needed)
  std::uint32_t has_missing;      // a missing angle point was stored (angle input); see last_missing_t
  std::uint64_t last_missing_t;   // index of the latest missing angle point
  std::uint64_t t_next;     // index of the next angle point
  std::uint64_t barrier;    // no increment may start before this point index
  std::uint64_t snap_t[2];  // t_next at the newer [0] and older [1] live snapshot
  std::int64_t x;           // last angle point, counts
  std::uint32_t last_raw32; // last valid raw counter (kAngleCounter32)
  std::uint32_t have_prev;
  Counters counters;
};

struct Estimator::Level {
  std::uint32_t m;
  std::uint32_t lag;            // m / d: ring slots between the points of one increment
  std::uint16_t ring;
  std::uint16_t overflow_bits;  // bit (N-1): an order-N increment was dropped on overflow (cumulative)
};

struct Estimator::Ring {
  std::uint64_t next_t;     // point index at which this ring takes its next point (a multiple of d)
  std::uint32_t d;
  std::uint32_t capacity;   // max_order * max lag + 1
  std::uint32_t head;       // slot of the newest point
  std::uint32_t data_off;   // byte offset of the int64 points
  std::uint8_t first_level; // range in the ring-level index list
  std::uint8_t level_end;
  std::uint8_t nested;      // every later ring's d is a multiple of this d: if this one skips, all do
  std::uint8_t pad;
};

const char* to_string(ConfigStatus s) {
  switch (s) {
    case ConfigStatus::kOk: return "ok";
    case ConfigStatus::kBadOrder: return "max_order must be 1..DRIFTWATCH_SF_MAX_ORDER";
    case ConfigStatus::kNoTaus: return "no tau values configured";
    case ConfigStatus::kTausNotAscending: return "tau multiples m must be >= 1 and strictly ascending";
    case ConfigStatus::kBadKind: return "unknown input kind";
    case ConfigStatus::kTooManyLevels: return "too many tau values (at most 64)";
    case ConfigStatus::kTooLarge: return "state would exceed 4 GiB";
    case ConfigStatus::kStorageTooSmall: return "storage smaller than state_bytes(config)";
    case ConfigStatus::kStorageMisaligned: return "storage not 16-byte aligned";
  }
  return "unknown status";
}

ConfigStatus Estimator::validate(const Config& c) {
  if (c.max_order < 1U || c.max_order > kMaxOrder) return ConfigStatus::kBadOrder;
  if (c.kind != InputKind::kRateCounts && c.kind != InputKind::kAngleCounts &&
      c.kind != InputKind::kAngleCounter32) {
    return ConfigStatus::kBadKind;
  }
  if (c.m_count == 0U || c.m_list == nullptr) return ConfigStatus::kNoTaus;
  if (c.m_count > kMaxLevels) return ConfigStatus::kTooManyLevels;
  for (std::size_t i = 0; i < c.m_count; ++i) {
    if (c.m_list[i] == 0U || (i > 0U && c.m_list[i] <= c.m_list[i - 1U])) return ConfigStatus::kTausNotAscending;
  }
  return state_bytes(c) == 0U ? ConfigStatus::kTooLarge : ConfigStatus::kOk;
}

namespace {
// Layout helper shared by state_bytes() and init(): distinct decimations and their ring capacities.
struct LayoutPlan {
  std::uint32_t ring_d[Estimator::kMaxLevels];
  std::uint64_t ring_cap[Estimator::kMaxLevels];
  std::uint32_t level_ring[Estimator::kMaxLevels];
  std::uint32_t ring_count = 0;
};

void plan_layout(const Config& c, LayoutPlan& plan) {
  plan.ring_count = 0;
  for (std::size_t i = 0; i < c.m_count; ++i) {
    const std::uint32_t d = decimation_for(c.m_list[i], c.overlap_p);
    const std::uint64_t lag = c.m_list[i] / d;
    std::uint32_t r = 0;
    while (r < plan.ring_count && plan.ring_d[r] != d) ++r;
    if (r == plan.ring_count) {
      plan.ring_d[r] = d;
      plan.ring_cap[r] = 0;
      ++plan.ring_count;
    }
    const std::uint64_t cap = static_cast<std::uint64_t>(c.max_order) * lag + 1U;
    if (cap > plan.ring_cap[r]) plan.ring_cap[r] = cap;
    plan.level_ring[i] = r;
  }
  // Rings in ascending d, so that a ring that skips a sample can stop the scan (see Ring::nested).
  for (std::uint32_t a = 1; a < plan.ring_count; ++a) {
    for (std::uint32_t b = a; b > 0U && plan.ring_d[b - 1U] > plan.ring_d[b]; --b) {
      const std::uint32_t d = plan.ring_d[b];
      plan.ring_d[b] = plan.ring_d[b - 1U];
      plan.ring_d[b - 1U] = d;
      const std::uint64_t cap = plan.ring_cap[b];
      plan.ring_cap[b] = plan.ring_cap[b - 1U];
      plan.ring_cap[b - 1U] = cap;
      for (std::size_t i = 0; i < c.m_count; ++i) {
        if (plan.level_ring[i] == b) {
          plan.level_ring[i] = b - 1U;
        } else if (plan.level_ring[i] == b - 1U) {
          plan.level_ring[i] = b;
        }
      }
    }
  }
}
}  // namespace

std::size_t Estimator::state_bytes(const Config& c) {
  if (c.max_order < 1U || c.max_order > kMaxOrder || c.m_count == 0U || c.m_count > kMaxLevels ||
      c.m_list == nullptr) {
    return 0;
  }
  LayoutPlan plan;
  plan_layout(c, plan);
  std::uint64_t bytes = align_up(sizeof(Header), 16);
  bytes += align_up(c.m_count * sizeof(Level), 16);
  bytes += align_up(plan.ring_count * sizeof(Ring), 16);
  bytes += align_up(c.m_count, 16);  // ring-level index list
  const std::uint64_t sets = c.live_window_points > 0U ? 3U : 1U;
  bytes += sets * c.m_count * c.max_order * sizeof(Accumulator);
  for (std::uint32_t r = 0; r < plan.ring_count; ++r) bytes += 8U * plan.ring_cap[r];
  if (bytes > 0xFFFFFFFFULL) return 0;
  return static_cast<std::size_t>(bytes);
}

ConfigStatus Estimator::init(const Config& c, void* storage, std::size_t storage_bytes) {
  base_ = nullptr;
  const ConfigStatus st = validate(c);
  if (st != ConfigStatus::kOk) return st;
  const std::size_t need = state_bytes(c);
  if (storage == nullptr || storage_bytes < need) return ConfigStatus::kStorageTooSmall;
  if ((reinterpret_cast<std::uintptr_t>(storage) % kStorageAlign) != 0U) return ConfigStatus::kStorageMisaligned;

  LayoutPlan plan;
  plan_layout(c, plan);
  auto* bytes = static_cast<unsigned char*>(storage);
  std::memset(bytes, 0, need);
  auto* h = reinterpret_cast<Header*>(bytes);
  h->magic = kMagic;
  h->version = kLayoutVersion;
  h->kind = static_cast<std::uint8_t>(c.kind);
  h->has_live = c.live_window_points > 0U ? 1U : 0U;
  h->fingerprint = fingerprint(c);
  h->total_bytes = need;
  h->level_count = static_cast<std::uint32_t>(c.m_count);
  h->ring_count = plan.ring_count;
  h->max_order = c.max_order;
  h->overlap_p = c.overlap_p;
  h->live_window = c.live_window_points;
  std::size_t off = align_up(sizeof(Header), 16);
  h->levels_off = static_cast<std::uint32_t>(off);
  off += align_up(c.m_count * sizeof(Level), 16);
  h->rings_off = static_cast<std::uint32_t>(off);
  off += align_up(plan.ring_count * sizeof(Ring), 16);
  h->ring_levels_off = static_cast<std::uint32_t>(off);
  off += align_up(c.m_count, 16);
  h->acc_off = static_cast<std::uint32_t>(off);
  const std::size_t sets = h->has_live != 0U ? 3U : 1U;
  off += sets * c.m_count * c.max_order * sizeof(Accumulator);
  h->points_off = static_cast<std::uint32_t>(off);

  base_ = bytes;
  // Levels keep the caller's (ascending m) order; each ring lists its levels by index.
  Level* lv = levels();
  Ring* rg = rings();
  std::uint8_t* ring_levels = base_ + h->ring_levels_off;
  for (std::size_t i = 0; i < c.m_count; ++i) {
    lv[i].m = c.m_list[i];
    lv[i].lag = c.m_list[i] / plan.ring_d[plan.level_ring[i]];
    lv[i].ring = static_cast<std::uint16_t>(plan.level_ring[i]);
  }
  std::uint32_t li = 0;
  std::uint32_t data_off = h->points_off;
  for (std::uint32_t r = 0; r < plan.ring_count; ++r) {
    rg[r].d = plan.ring_d[r];
    rg[r].capacity = static_cast<std::uint32_t>(plan.ring_cap[r]);
    rg[r].data_off = data_off;
    data_off += static_cast<std::uint32_t>(8U * plan.ring_cap[r]);
    rg[r].first_level = static_cast<std::uint8_t>(li);
    for (std::size_t i = 0; i < c.m_count; ++i) {
      if (plan.level_ring[i] == r) ring_levels[li++] = static_cast<std::uint8_t>(i);
    }
    rg[r].level_end = static_cast<std::uint8_t>(li);
    bool nested = true;
    for (std::uint32_t q = r + 1U; q < plan.ring_count; ++q) nested = nested && (plan.ring_d[q] % plan.ring_d[r] == 0U);
    rg[r].nested = nested ? 1U : 0U;
  }
  reset();
  return ConfigStatus::kOk;
}

Estimator::Header* Estimator::header() { return reinterpret_cast<Header*>(base_); }
const Estimator::Header* Estimator::header() const { return reinterpret_cast<const Header*>(base_); }
Estimator::Level* Estimator::levels() { return reinterpret_cast<Level*>(base_ + header()->levels_off); }
const Estimator::Level* Estimator::levels() const {
  return reinterpret_cast<const Level*>(base_ + header()->levels_off);
}
Estimator::Ring* Estimator::rings() { return reinterpret_cast<Ring*>(base_ + header()->rings_off); }
const Estimator::Ring* Estimator::rings() const { return reinterpret_cast<const Ring*>(base_ + header()->rings_off); }
Accumulator* Estimator::acc(std::size_t set) {
  const Header* h = header();
  return reinterpret_cast<Accumulator*>(base_ + h->acc_off) + set * h->level_count * h->max_order;
}
const Accumulator* Estimator::acc(std::size_t set) const {
  const Header* h = header();
  return reinterpret_cast<const Accumulator*>(base_ + h->acc_off) + set * h->level_count * h->max_order;
}
std::int64_t* Estimator::points(std::uint32_t offset) { return reinterpret_cast<std::int64_t*>(base_ + offset); }

void Estimator::reset() {
  if (base_ == nullptr) return;
  Header* h = header();
  const std::size_t sets = h->has_live != 0U ? 3U : 1U;
  Accumulator* all = acc(0);
  for (std::size_t i = 0; i < sets * h->level_count * h->max_order; ++i) all[i] = Accumulator{};
  Level* lv = levels();
  for (std::uint32_t i = 0; i < h->level_count; ++i) lv[i].overflow_bits = 0;
  Ring* rg = rings();
  for (std::uint32_t r = 0; r < h->ring_count; ++r) {
    rg[r].head = rg[r].capacity - 1U;
    rg[r].next_t = 0;
  }
  h->wide = 0;
  h->has_missing = 0;
  h->last_missing_t = 0;
  h->snap_t[0] = 0;
  h->snap_t[1] = 0;
  h->t_next = 0;
  h->barrier = 0;
  h->x = 0;
  h->last_raw32 = 0;
  h->have_prev = 0;
  h->live_countdown = h->live_window;
  h->counters = Counters{};
  // Rate samples y_1..y_n integrate to x_0 = 0, x_1, ..., x_n: the origin is a real angle point.
  if (static_cast<InputKind>(h->kind) == InputKind::kRateCounts) push_point(0, false);
}

void Estimator::push(std::int64_t value, SampleStatus status) {
  Header* h = header();
  ++h->counters.samples;
  const bool missing = status != SampleStatus::kValid;
  if (status == SampleStatus::kMissing) ++h->counters.missing;
  if (status == SampleStatus::kSaturated) ++h->counters.saturated;
  const std::uint64_t t = h->t_next;
  switch (static_cast<InputKind>(h->kind)) {
    case InputKind::kRateCounts: {
      if (missing) {
        // x_t cannot be known: keep the angle continuous and forbid increments that span the gap.
        h->barrier = t;
      } else {
        std::int64_t x = 0;
        if (__builtin_add_overflow(h->x, value, &x)) {
          ++h->counters.input_overflows;
          x = 0;
          h->barrier = t;
        }
        h->x = x;
      }
      push_point(h->x, false);
      break;
    }
    case InputKind::kAngleCounts: {
      if (!missing && value == kMissingPoint) {
        // The one reserved angle value: treated as an overflowed input.
        ++h->counters.input_overflows;
        push_point(0, true);
        break;
      }
      h->x = value;
      push_point(value, missing);
      break;
    }
    case InputKind::kAngleCounter32: {
      if (missing) {
        push_point(0, true);
        break;
      }
      const std::uint32_t raw = static_cast<std::uint32_t>(static_cast<std::uint64_t>(value) & 0xFFFFFFFFU);
      if (h->have_prev == 0U) {
        h->x = 0;
        h->have_prev = 1;
      } else {
        // Two's-complement difference of the wrapping counter, exact while |step| < 2^31.
        const std::uint32_t diff = raw - h->last_raw32;
        const std::int64_t step =
            diff >= 0x80000000U ? -static_cast<std::int64_t>(0x100000000ULL - diff) : static_cast<std::int64_t>(diff);
        std::int64_t x = 0;
        if (__builtin_add_overflow(h->x, step, &x) || x == kMissingPoint) {
          ++h->counters.input_overflows;
          x = 0;
          h->barrier = t;
        }
        h->x = x;
      }
      h->last_raw32 = raw;
      push_point(h->x, false);
      break;
    }
  }
}

void Estimator::push_point(std::int64_t x, bool point_missing) {
  Header* h = header();
  const std::uint64_t t = h->t_next;
  if (!point_missing && static_cast<std::uint64_t>(x ^ (x >> 63U)) >= kSafeMagnitude) h->wide = 1;
  if (point_missing) {
    h->has_missing = 1;
    h->last_missing_t = t;
  }
  Ring* rg = rings();
  Level* lv = levels();
  const std::uint8_t* ring_levels = base_ + h->ring_levels_off;
  for (std::uint32_t r = 0; r < h->ring_count; ++r) {
    Ring& ring = rg[r];
    if (ring.next_t != t) {
      if (ring.nested != 0U) break;
      continue;
    }
    ring.next_t = t + ring.d;
    ring.head = ring.head + 1U == ring.capacity ? 0U : ring.head + 1U;
    points(ring.data_off)[ring.head] = point_missing ? kMissingPoint : x;
    for (std::uint32_t k = ring.first_level; k < ring.level_end; ++k) update_level(lv[ring_levels[k]], ring, t);
  }
  h->t_next = t + 1U;
  ++h->counters.points;
  if (h->has_live != 0U) {
    if (--h->live_countdown == 0U) {
      rotate_live();
      h->live_countdown = h->live_window;
    }
  }
}

namespace {

// Adds one increment to its accumulator; false (accumulator unchanged) if a sum would overflow.
// Only the sum of squares can overflow: |sum| <= count * 2^63 < 2^127 for any count < 2^64.
inline bool accumulate(Accumulator& a, std::int64_t inc) {
  const std::uint64_t mag = wide::magnitude(inc);
  if (!wide::add(a.sumsq, wide::mul(mag, mag))) return false;
  (void)wide::add(a.sum, inc);
  ++a.count;
  return true;
}

// Difference table for V valid orders (V + 1 points), fully unrolled. Eq. 4: after round n,
// p[0] = d^n Phi(t - n m, m) = sum_j (-1)^(n-j) C(n, j) x(t - (n - j) m).
// Returns the lowest order whose computation overflowed int64 (V + 1 if none).
template <unsigned V>
inline unsigned difference_table(std::int64_t (&p)[kMaxOrder + 1], Accumulator* a, unsigned& acc_failed_bits,
                                 bool wide_points) {
  if (!wide_points) {  // every point in the history has |x| < 2^58: no subtraction can overflow
    for (unsigned n = 1; n <= V; ++n) {
      for (unsigned i = 0; i + n <= V; ++i) p[i] -= p[i + 1U];
      if (!accumulate(a[n - 1U], p[0])) acc_failed_bits |= 1U << (n - 1U);
    }
    return V + 1U;
  }
  for (unsigned n = 1; n <= V; ++n) {
    bool ovf = false;
    for (unsigned i = 0; i + n <= V; ++i) ovf |= __builtin_sub_overflow(p[i], p[i + 1U], &p[i]);
    if (ovf) return n;
    if (!accumulate(a[n - 1U], p[0])) acc_failed_bits |= 1U << (n - 1U);
  }
  return V + 1U;
}

}  // namespace

void Estimator::update_level(Level& lv, const Ring& ring, std::uint64_t t) {
  const Header* h = header();
  const unsigned n_max = h->max_order;
  // Highest order whose increment starts at or after the barrier (point 0, a rate gap, a re-based
  // angle): order n starts at t - n m.
  unsigned v = n_max;
  if (static_cast<std::uint64_t>(n_max) * lv.m + h->barrier > t) {  // only near the start or a gap
    v = 0;
    while (v < n_max && static_cast<std::uint64_t>(v + 1U) * lv.m + h->barrier <= t) ++v;
    if (v == 0U) return;
  }

  // p[i] = x(t - i m), i = 0..v.
  std::int64_t p[kMaxOrder + 1];
  const std::int64_t* data = reinterpret_cast<const std::int64_t*>(base_ + ring.data_off);
  std::int64_t idx = ring.head;
  const std::int64_t lag = lv.lag;
  const std::int64_t cap = ring.capacity;
  for (unsigned i = 0; i <= v; ++i) {
    p[i] = data[idx];
    idx -= lag;
    idx += (idx >> 63U) & cap;  // branch-free wrap; lag < capacity
  }
  if (static_cast<InputKind>(h->kind) != InputKind::kRateCounts) {
    // Orders that would use a missing angle point are skipped.
    for (unsigned i = 0; i <= v; ++i) {
      if (p[i] == kMissingPoint) {
        v = i == 0U ? 0U : i - 1U;
        break;
      }
    }
    if (v == 0U) return;
  }

  accumulate_points(lv, p, v);
}

void Estimator::accumulate_points(Level& lv, std::int64_t* pts, unsigned v) {
  const Header* h = header();
  std::int64_t (&p)[kMaxOrder + 1] = *reinterpret_cast<std::int64_t (*)[kMaxOrder + 1]>(pts);
  Accumulator* a = acc(0) + static_cast<std::size_t>(&lv - levels()) * h->max_order;
  unsigned failed_bits = 0;
  unsigned ovf_order = 0;
  switch (v) {
    case 1: ovf_order = difference_table<1>(p, a, failed_bits, h->wide != 0U); break;
#if DRIFTWATCH_SF_MAX_ORDER >= 2
    case 2: ovf_order = difference_table<2>(p, a, failed_bits, h->wide != 0U); break;
#endif
#if DRIFTWATCH_SF_MAX_ORDER >= 3
    case 3: ovf_order = difference_table<3>(p, a, failed_bits, h->wide != 0U); break;
#endif
#if DRIFTWATCH_SF_MAX_ORDER >= 4
    case 4: ovf_order = difference_table<4>(p, a, failed_bits, h->wide != 0U); break;
#endif
    default: return;
  }
  for (unsigned k = ovf_order; k <= v; ++k) failed_bits |= 1U << (k - 1U);
  if (failed_bits != 0U) lv.overflow_bits = static_cast<std::uint16_t>(lv.overflow_bits | failed_bits);
}

void Estimator::rotate_live() {
  Header* h = header();
  const std::size_t n = static_cast<std::size_t>(h->level_count) * h->max_order;
  Accumulator* older = acc(2);
  Accumulator* newer = acc(1);
  const Accumulator* cum = acc(0);
  for (std::size_t i = 0; i < n; ++i) {
    older[i] = newer[i];
    newer[i] = cum[i];
  }
  h->snap_t[1] = h->snap_t[0];
  h->snap_t[0] = h->t_next;
}

std::size_t Estimator::level_count() const { return base_ != nullptr ? header()->level_count : 0U; }
unsigned Estimator::max_order() const { return base_ != nullptr ? header()->max_order : 0U; }
InputKind Estimator::kind() const { return static_cast<InputKind>(header()->kind); }
std::uint32_t Estimator::overlap_p() const { return header()->overlap_p; }
std::uint32_t Estimator::m_at(std::size_t level) const { return levels()[level].m; }
std::uint32_t Estimator::decimation_at(std::size_t level) const { return rings()[levels()[level].ring].d; }
bool Estimator::has_live() const { return header()->has_live != 0U; }
Counters Estimator::counters() const { return header()->counters; }
std::size_t Estimator::used_bytes() const { return base_ != nullptr ? static_cast<std::size_t>(header()->total_bytes) : 0U; }

// ---------------------------------------------------------------------------------------------------
// Block path: the same arithmetic as push() for runs of valid samples, organised so that the levels of
// the undecimated ring (d = 1) run as straight loops over contiguous point runs (vectorisable), with
// 64-bit partial sums per run committed into the 128-bit accumulators once per run.

namespace {

#ifndef DRIFTWATCH_SF_BLOCK_POINTS
#define DRIFTWATCH_SF_BLOCK_POINTS 4096
#endif
// Samples per chunk of push_block(). The chunk's angle points live on the stack: 8 * (1.5 kBlockPoints) bytes
// (48 KiB at 4096; the bare-metal build sets 256, 3 KiB). Longer chunks spread each run's set-up (and the
// splits where a run's sources cross from a ring into the chunk) over more increments.
constexpr std::size_t kBlockPoints = DRIFTWATCH_SF_BLOCK_POINTS;
static_assert(kBlockPoints >= 16U && kBlockPoints <= 4096U, "DRIFTWATCH_SF_BLOCK_POINTS must be 16..4096");
// One kernel call covers at most kRunMax = 2^11 increments with 64-bit partial sums, exact under a bound on
// every |d^N| of the call that the kernel checks by ORing (d^N + half) over the call: the OR stays below
// 2 half exactly when every term lies in [-half, half).
//  - narrow (half = 2^26): the low 32 bits of d^N, read as signed, are d^N itself, so one 32 x 32 -> 64
//    multiply gives the exact square; each square <= 2^52, a call's sum of squares <= 2^63.
//  - wide (half = 2^51): d = h 2^26 + l with l = d mod 2^26 in [0, 2^26) and h = floor(d / 2^26) in
//    [-2^25, 2^25), so d^2 = h^2 2^52 + h l 2^27 + l^2 from three 32 x 32 -> 64 multiplies; over a call
//    sum l^2 < 2^63, |sum h l| < 2^62 and sum h^2 <= 2^61 are exact in 64 bits and are combined once per call
//    in 128 bits. (The low 32 bits of d >> 26, logical or arithmetic, are h whenever h fits 32 bits.)
// The sum of increments stays below 2^62 in both. A call outside its bound is discarded: a narrow call is
// redone wide, a wide one takes the 128-bit per-increment path. The sums are the same exact integers
// whichever kernel formed them.
constexpr std::size_t kRunMax = 2048;
constexpr std::uint64_t kHalfBound = std::uint64_t{1} << 26U;
constexpr std::uint64_t kBlockBound = std::uint64_t{1} << 27U;
constexpr std::uint64_t kWideHalfBound = std::uint64_t{1} << 51U;
constexpr std::uint64_t kWideBound = std::uint64_t{1} << 52U;
constexpr unsigned kWideLowBits = 26U;
constexpr std::uint64_t kWideLowMask = (std::uint64_t{1} << kWideLowBits) - 1U;
// A ring that takes fewer points than this from a chunk takes them point by point (push()'s path): a run's
// set-up would cost more than it saves (on an octave ladder, the rings with d > kBlockPoints / 32).
constexpr std::size_t kMinRunPoints = 32;
#ifndef DRIFTWATCH_SF_BLOCK_HISTORY
#define DRIFTWATCH_SF_BLOCK_HISTORY 256
#endif
// Rings with capacity - 1 <= kHistoryMax (max_order * max lag: 64 for N = 4, P = 16) are read as one
// contiguous array per chunk (their history copied in front of the chunk's points); larger rings (full
// overlap) are read in place, with runs split where they wrap.
constexpr std::size_t kHistoryMax = DRIFTWATCH_SF_BLOCK_HISTORY;

// A kernel call's partial sums, modulo 2^64 (exact, and read as signed where signed, inside the call's bound).
struct RunSums {
  std::uint64_t s1[kMaxOrder];  // sum of d^N (signed)
  std::uint64_t ll[kMaxOrder];  // narrow: sum of (d^N)^2; wide: sum of l^2
  std::uint64_t hl[kMaxOrder];  // wide: sum of h l (signed)
  std::uint64_t hh[kMaxOrder];  // wide: sum of h^2
  std::uint64_t bound;          // OR over the call and its orders of (d^N + half)
};

// The exact sum of squares of order k + 1 of a call within its bound: h^2 2^52 + h l 2^27 + l^2 summed (< 2^116).
wide::U128 run_sumsq(const RunSums& rs, unsigned k) {
  wide::U128 s{rs.hh[k] << 52U, rs.hh[k] >> 12U};
  (void)wide::add(s, wide::U128{rs.ll[k], 0U});
  const auto hl = static_cast<std::int64_t>(rs.hl[k]);
  const std::uint64_t mag = wide::magnitude(hl);
  const wide::U128 cross{mag << 27U, mag >> 37U};
  // A negative cross term never exceeds the other two: their total is a sum of squares.
  if (hl >= 0) {
    (void)wide::add(s, cross);
  } else {
    (void)wide::sub(s, cross);
  }
  return s;
}

// The per-increment step shared by the kernels: sum, exact square (within the bound), bound word. Unsigned
// (modular) sums, so that a call beyond its bound, whose sums are discarded, has no signed overflow.
template <bool Wide>
inline void fold(std::int64_t v, RunSums& rs, unsigned k) {
  const auto u = static_cast<std::uint64_t>(v);
  rs.s1[k] += u;
  if constexpr (Wide) {
    const std::uint64_t l = u & kWideLowMask;
    const auto h = static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint32_t>(u >> kWideLowBits)));
    rs.ll[k] += l * l;
    rs.hl[k] += static_cast<std::uint64_t>(h * static_cast<std::int64_t>(l));
    rs.hh[k] += static_cast<std::uint64_t>(h * h);
    rs.bound |= u + kWideHalfBound;
  } else {
    const auto lo = static_cast<std::int64_t>(static_cast<std::int32_t>(static_cast<std::uint32_t>(u)));
    rs.ll[k] += static_cast<std::uint64_t>(lo * lo);
    rs.bound |= u + kHalfBound;
  }
}

// Increments j = begin .. len - 1 of a run: src[i][j] = x(t_j - i m). Eq. 4 by successive differences:
// after round n, p0 = d^n.
template <unsigned V, bool Wide>
inline void run_scalar(const std::int64_t* const* src, std::size_t begin, std::size_t len, RunSums& rs) {
  for (std::size_t j = begin; j < len; ++j) {
    std::int64_t p[V + 1];
    for (unsigned i = 0; i <= V; ++i) p[i] = src[i][j];
    for (unsigned n = 1; n <= V; ++n) {
      for (unsigned i = 0; i + n <= V; ++i) p[i] -= p[i + 1U];
      fold<Wide>(p[0], rs, n - 1U);
    }
  }
}

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(DRIFTWATCH_NO_AVX2)
#define DRIFTWATCH_SF_AVX2 1
// Four increments per step in 64-bit lanes; vpmuldq / vpmuludq square the low 32 bits of each lane (narrow)
// or multiply the halves h and l (wide).
__attribute__((target("avx2"))) inline std::uint64_t lane_sum(__m256i v) {
  alignas(32) std::uint64_t lane[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lane), v);
  return lane[0] + lane[1] + lane[2] + lane[3];
}

template <unsigned V, bool Wide>
__attribute__((target("avx2"))) void run_kernel_avx2(const std::int64_t* const* src, std::size_t len,
                                                     RunSums& out) {
  __m256i a1[V];
  __m256i ll[V];
  __m256i hl[V];
  __m256i hh[V];
  for (unsigned n = 0; n < V; ++n) {
    a1[n] = _mm256_setzero_si256();
    ll[n] = _mm256_setzero_si256();
    hl[n] = _mm256_setzero_si256();
    hh[n] = _mm256_setzero_si256();
  }
  __m256i bd = _mm256_setzero_si256();
  const __m256i off = _mm256_set1_epi64x(static_cast<long long>(Wide ? kWideHalfBound : kHalfBound));
  const __m256i mask = _mm256_set1_epi64x(static_cast<long long>(kWideLowMask));
  std::size_t j = 0;
  // Two steps per loop trip: the loop's own count, compare and branch are a sixth of a step's instructions.
#pragma GCC unroll 2
  for (; j + 4U <= len; j += 4U) {
    __m256i p[V + 1];
    for (unsigned i = 0; i <= V; ++i) p[i] = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(src[i] + j));
    // Narrow: half added to the newest point once, so that every order's p0 is d^N + half (the differences
    // carry it through): the bound word without an add per order; the sums are of d^N + half and its square,
    // taken back to those of d^N once per call (below).
    if constexpr (!Wide) p[0] = _mm256_add_epi64(p[0], off);
    for (unsigned n = 1; n <= V; ++n) {
      for (unsigned i = 0; i + n <= V; ++i) p[i] = _mm256_sub_epi64(p[i], p[i + 1U]);
      a1[n - 1U] = _mm256_add_epi64(a1[n - 1U], p[0]);
      if constexpr (Wide) {
        const __m256i l = _mm256_and_si256(p[0], mask);
        const __m256i h = _mm256_srli_epi64(p[0], static_cast<int>(kWideLowBits));
        ll[n - 1U] = _mm256_add_epi64(ll[n - 1U], _mm256_mul_epu32(l, l));
        hl[n - 1U] = _mm256_add_epi64(hl[n - 1U], _mm256_mul_epi32(h, l));
        hh[n - 1U] = _mm256_add_epi64(hh[n - 1U], _mm256_mul_epi32(h, h));
        bd = _mm256_or_si256(bd, _mm256_add_epi64(p[0], off));
      } else {
        // Within the bound d^N + half lies in [0, 2^27): its low 32 bits are itself, the square exact.
        ll[n - 1U] = _mm256_add_epi64(ll[n - 1U], _mm256_mul_epu32(p[0], p[0]));
        bd = _mm256_or_si256(bd, p[0]);
      }
    }
  }
  for (unsigned n = 0; n < V; ++n) {
    out.s1[n] = lane_sum(a1[n]);
    out.ll[n] = lane_sum(ll[n]);
    out.hl[n] = Wide ? lane_sum(hl[n]) : 0U;
    out.hh[n] = Wide ? lane_sum(hh[n]) : 0U;
    if constexpr (!Wide) {
      // j increments of d + half (h = half): sum d = sum (d + h) - j h, sum d^2 = sum (d + h)^2 - 2 h sum d - j h^2,
      // modulo 2^64 like every sum here: exact within the bound, where sum d^2 <= 2^63 (the terms above wrap).
      const std::uint64_t c = j;
      out.s1[n] -= c * kHalfBound;
      out.ll[n] -= 2U * kHalfBound * out.s1[n] + c * (kHalfBound * kHalfBound);
    }
  }
  alignas(32) std::uint64_t lane[4];
  _mm256_store_si256(reinterpret_cast<__m256i*>(lane), bd);
  out.bound = lane[0] | lane[1] | lane[2] | lane[3];
  run_scalar<V, Wide>(src, j, len, out);
}

// The wide kernel on AVX-512 IFMA, eight increments per step: vpmadd52luq / vpmadd52huq add the low and the
// high 52 bits of |d|^2 (|d| < 2^52, a 104-bit product) to two 64-bit sums, s = hi 2^52 + lo: RunSums' hh and
// ll (hl = 0). Exact while every |d^N| < 2^52 (the OR of |d^N| over the call is below 2^52): per call
// sum lo < 2^63 and sum hi < 2^63; vpabsq of -2^63 keeps bit 63, so it fails the bound.
// Lane sum and OR by hand: GCC 12's _mm512_reduce_* warn (-Wuninitialized) inside their own header.
__attribute__((target("avx512f"))) inline std::uint64_t lane_sum(__m512i v) {
  alignas(64) std::uint64_t lane[8];
  _mm512_store_si512(lane, v);
  return lane[0] + lane[1] + lane[2] + lane[3] + lane[4] + lane[5] + lane[6] + lane[7];
}
__attribute__((target("avx512f"))) inline std::uint64_t lane_or(__m512i v) {
  alignas(64) std::uint64_t lane[8];
  _mm512_store_si512(lane, v);
  return lane[0] | lane[1] | lane[2] | lane[3] | lane[4] | lane[5] | lane[6] | lane[7];
}

template <unsigned V>
__attribute__((target("avx512f,avx512ifma"))) void run_kernel_ifma(const std::int64_t* const* src, std::size_t len,
                                                                 RunSums& out) {
  __m512i a1[V];
  __m512i lo[V];
  __m512i hi[V];
  for (unsigned n = 0; n < V; ++n) {
    a1[n] = _mm512_setzero_si512();
    lo[n] = _mm512_setzero_si512();
    hi[n] = _mm512_setzero_si512();
  }
  __m512i bd = _mm512_setzero_si512();
  std::size_t j = 0;
  for (; j + 8U <= len; j += 8U) {
    __m512i p[V + 1];
    for (unsigned i = 0; i <= V; ++i) p[i] = _mm512_loadu_si512(src[i] + j);
    for (unsigned n = 1; n <= V; ++n) {
      for (unsigned i = 0; i + n <= V; ++i) p[i] = _mm512_sub_epi64(p[i], p[i + 1U]);
      a1[n - 1U] = _mm512_add_epi64(a1[n - 1U], p[0]);
      const __m512i mag = _mm512_maskz_abs_epi64(0xFF, p[0]);  // (the unmasked form warns in GCC 12)
      lo[n - 1U] = _mm512_madd52lo_epu64(lo[n - 1U], mag, mag);
      hi[n - 1U] = _mm512_madd52hi_epu64(hi[n - 1U], mag, mag);
      bd = _mm512_or_si512(bd, mag);
    }
  }
  for (unsigned n = 0; n < V; ++n) {
    out.s1[n] = lane_sum(a1[n]);
    out.ll[n] = lane_sum(lo[n]);
    out.hh[n] = lane_sum(hi[n]);
    out.hl[n] = 0U;
  }
  // The tail through the scalar wide step: its bound word (d + 2^51) and its three sums add to these.
  out.bound = lane_or(bd);
  run_scalar<V, true>(src, j, len, out);
}

// DRIFTWATCH_NO_AVX512 leaves the IFMA kernel out of the build; set_kernel_cap() leaves it unused at run time.
bool have_ifma() {
#ifdef DRIFTWATCH_NO_AVX512
  return false;
#else
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512ifma");
  return yes && kernel_cap() == KernelCap::kBest;
#endif
}

bool have_avx2() {
  static const bool yes = __builtin_cpu_supports("avx2");
  return yes && kernel_cap() != KernelCap::kScalar;
}
#endif

template <unsigned V, bool Wide>
void run_kernel(const std::int64_t* const* src, std::size_t len, RunSums& out) {
  out = RunSums{};
#ifdef DRIFTWATCH_SF_AVX2
  if (Wide && have_ifma()) {
    run_kernel_ifma<V>(src, len, out);
    return;
  }
  if (have_avx2()) {
    run_kernel_avx2<V, Wide>(src, len, out);
    return;
  }
#endif
  run_scalar<V, Wide>(src, 0, len, out);
}

template <bool Wide>
void run_dispatch(unsigned v, const std::int64_t* const* src, std::size_t len, RunSums& out) {
  switch (v) {
    case 1: run_kernel<1, Wide>(src, len, out); break;
#if DRIFTWATCH_SF_MAX_ORDER >= 2
    case 2: run_kernel<2, Wide>(src, len, out); break;
#endif
#if DRIFTWATCH_SF_MAX_ORDER >= 3
    case 3: run_kernel<3, Wide>(src, len, out); break;
#endif
#if DRIFTWATCH_SF_MAX_ORDER >= 4
    case 4: run_kernel<4, Wide>(src, len, out); break;
#endif
    default: break;
  }
}

// Whether a level's increments are usually beyond the narrow kernel's bound: the mean square of some order
// at or above 2^46 (rms 2^23, an eighth of the bound). It only chooses the kernel tried first.
// With AVX-512 IFMA the wide kernel costs what the narrow one does and is always first.
bool wide_first(const Accumulator* a, unsigned v) {
#ifdef DRIFTWATCH_SF_AVX2
  if (have_ifma()) return true;
#endif
  for (unsigned k = 0; k < v; ++k) {
    if (a[k].count == 0U) continue;
    wide::U128 rest = a[k].sumsq;
    if (wide::sub(rest, wide::U128{a[k].count << 46U, a[k].count >> 18U})) return true;
  }
  return false;
}

}  // namespace

// Where a level's run reads its points. RingSource: the ring as it is before the chunk (newest point u0 - 1 at
// slot head) followed by the chunk's points; a run must split where a source crosses from the ring into the
// chunk (q = u0) or wraps in the ring (q = u0 - 1 - head, the point at slot 0). LinearSource: the ring's
// newest capacity - 1 points copied in order just before the chunk's points, so no run splits.
struct Estimator::RingSource {
  const std::int64_t* data;
  const std::int64_t* x_new;
  std::uint64_t u0;
  std::int64_t head;
  std::int64_t cap;
  const std::int64_t* at(std::uint64_t q) const {
    if (q >= u0) return x_new + (q - u0);
    std::int64_t slot = head - static_cast<std::int64_t>(u0 - 1U - q);
    if (slot < 0) slot += cap;
    return data + slot;
  }
  std::uint64_t run_end(std::uint64_t ta, std::uint64_t tb, unsigned vmax, std::uint64_t m) const {
    const std::uint64_t q_wrap = u0 - 1U - static_cast<std::uint64_t>(head);
    for (unsigned i = 1; i <= vmax; ++i) {
      const std::uint64_t b1 = u0 + i * m;
      if (b1 > ta && b1 < tb) tb = b1;
      const std::uint64_t b2 = q_wrap + i * m;
      if (b2 > ta && b2 < tb) tb = b2;
    }
    return tb;
  }
};

struct Estimator::LinearSource {
  const std::int64_t* x_new;  // x_new[i] = ring point u0 + i, valid for i >= -(capacity - 1)
  std::uint64_t u0;
  const std::int64_t* at(std::uint64_t q) const {
    return x_new + (static_cast<std::int64_t>(q) - static_cast<std::int64_t>(u0));
  }
  std::uint64_t run_end(std::uint64_t, std::uint64_t tb, unsigned, std::uint64_t) const { return tb; }
};

void Estimator::push_block(const std::int64_t* values, std::size_t n) {
  if (base_ == nullptr || values == nullptr) return;
  while (n > 0U) {
    std::size_t chunk = n < kBlockPoints ? n : kBlockPoints;
    const Header* h = header();
    // A live rotation happens after the point that brings the countdown to 0: end the chunk there.
    if (h->has_live != 0U && chunk > h->live_countdown) chunk = h->live_countdown;
    push_block_chunk(values, chunk);
    values += chunk;
    n -= chunk;
  }
}

void Estimator::push_block_chunk(const std::int64_t* values, std::size_t n) {
  Header* h = header();
  Ring* rg = rings();
  const auto kind = static_cast<InputKind>(h->kind);
  // Points of this chunk, with every check push() would make; any event (overflow, a reserved value, a
  // wide angle, the first counter sample) sends the chunk through push() instead.
  std::int64_t xs_lin[kHistoryMax + kBlockPoints];
  std::int64_t* const xs = xs_lin + kHistoryMax;
  bool simple = h->wide == 0U && rg[0].d == 1U && h->ring_count > 0U;
  std::int64_t x = h->x;
  std::uint32_t raw_prev = h->last_raw32;
  if (kind == InputKind::kAngleCounter32 && h->have_prev == 0U) simple = false;
  bool done = false;
  if (simple && kind == InputKind::kRateCounts) {
    // Common case: every |y| < 2^31 and |x| < 2^57 before the chunk: n <= 4096 steps keep |x| < 2^58, so
    // neither the integration nor the wide-angle check can fire.
    std::uint64_t big = 0;
#pragma GCC unroll 8
    for (std::size_t i = 0; i < n; ++i) big |= static_cast<std::uint64_t>(values[i]) + (std::uint64_t{1} << 31U);
    if (big < (std::uint64_t{1} << 32U) && static_cast<std::uint64_t>(x ^ (x >> 63U)) < (std::uint64_t{1} << 57U)) {
      // Unrolled: the loop's own count, compare and branch cost more than its add and store.
#pragma GCC unroll 4
      for (std::size_t i = 0; i < n; ++i) {
        x += values[i];
        xs[i] = x;
      }
      done = true;
    }
  }
  for (std::size_t i = 0; i < n && simple && !done; ++i) {
    switch (kind) {
      case InputKind::kRateCounts:
        if (__builtin_add_overflow(x, values[i], &x)) simple = false;
        break;
      case InputKind::kAngleCounts:
        x = values[i];
        if (x == kMissingPoint) simple = false;
        break;
      case InputKind::kAngleCounter32: {
        const std::uint32_t raw = static_cast<std::uint32_t>(static_cast<std::uint64_t>(values[i]) & 0xFFFFFFFFU);
        const std::uint32_t diff = raw - raw_prev;
        const std::int64_t step =
            diff >= 0x80000000U ? -static_cast<std::int64_t>(0x100000000ULL - diff) : static_cast<std::int64_t>(diff);
        if (__builtin_add_overflow(x, step, &x) || x == kMissingPoint) simple = false;
        raw_prev = raw;
        break;
      }
    }
    if (static_cast<std::uint64_t>(x ^ (x >> 63U)) >= kSafeMagnitude) simple = false;
    xs[i] = x;
  }
  if (!simple) {
    for (std::size_t i = 0; i < n; ++i) push(values[i], SampleStatus::kValid);
    return;
  }

  const std::uint64_t t0 = h->t_next;
  Level* lv = levels();
  const std::uint8_t* ring_levels = base_ + h->ring_levels_off;
  // Each ring on its own (a level reads only its ring): the chunk's points it takes (every d-th), its
  // levels over all of them, then the points go in. Ring 0 has d = 1 and reads xs itself.
  // xs and xr sit right after room for a ring's history: a ring whose capacity - 1 <= kHistoryMax copies its
  // newest points there, in order, so that its levels read one contiguous array (LinearSource).
  std::int64_t xr_lin[kHistoryMax + kBlockPoints / 2U + 1U];
  std::int64_t* const xr = xr_lin + kHistoryMax;
  for (std::uint32_t r = 0; r < h->ring_count; ++r) {
    Ring& ring = rg[r];
    if (ring.next_t >= t0 + n) continue;
    const std::uint64_t first = ring.next_t;
    std::int64_t* data = points(ring.data_off);
    const std::size_t k = static_cast<std::size_t>((t0 + n - 1U - first) / ring.d + 1U);
    if (k < kMinRunPoints) {
      // Few points: push()'s per-point path (same slots, same order of operations).
      for (std::uint64_t t = first; t < t0 + n; t += ring.d) {
        ring.head = ring.head + 1U == ring.capacity ? 0U : ring.head + 1U;
        data[ring.head] = xs[t - t0];
        for (std::uint32_t q = ring.first_level; q < ring.level_end; ++q) update_level(lv[ring_levels[q]], ring, t);
      }
      ring.next_t = first + static_cast<std::uint64_t>(k) * ring.d;
      continue;
    }
    std::int64_t* pts = xs;
    if (ring.d != 1U) {
      const std::int64_t* from = xs + (first - t0);
      for (std::size_t i = 0; i < k; ++i) xr[i] = from[i * ring.d];
      pts = xr;
    }
    const std::size_t cap = ring.capacity;
    if (cap - 1U <= kHistoryMax) {
      // History in order before the chunk's points: slots head+1 .. cap-1 (older), then 0 .. head (newer).
      const std::size_t hist = cap - 1U;
      const std::size_t newest = ring.head;  // slot of ring point u0 - 1
      const std::size_t tail_len = hist < newest + 1U ? hist : newest + 1U;  // from slots newest-tail_len+1..newest
      std::memcpy(pts - tail_len, data + (newest + 1U - tail_len), tail_len * sizeof(std::int64_t));
      std::memcpy(pts - hist, data + cap - (hist - tail_len), (hist - tail_len) * sizeof(std::int64_t));
      const LinearSource src{pts, first / ring.d};
      for (std::uint32_t q = ring.first_level; q < ring.level_end; ++q) block_level(lv[ring_levels[q]], ring, src, k, first);
    } else {
      const RingSource src{data, pts, first / ring.d, static_cast<std::int64_t>(ring.head), static_cast<std::int64_t>(cap)};
      for (std::uint32_t q = ring.first_level; q < ring.level_end; ++q) block_level(lv[ring_levels[q]], ring, src, k, first);
    }
    // The newest min(k, capacity) points into the slots push() would have put them in: point i of the
    // chunk goes to (head + 1 + i) mod capacity.
    const std::size_t keep = k < cap ? k : cap;
    const std::size_t slot = (static_cast<std::size_t>(ring.head) + 1U + (k - keep)) % cap;
    const std::size_t first_len = keep < cap - slot ? keep : cap - slot;
    std::memcpy(data + slot, pts + (k - keep), first_len * sizeof(std::int64_t));
    std::memcpy(data, pts + (k - keep) + first_len, (keep - first_len) * sizeof(std::int64_t));
    ring.head = static_cast<std::uint32_t>((static_cast<std::size_t>(ring.head) + k) % cap);
    ring.next_t = first + static_cast<std::uint64_t>(k) * ring.d;
  }
  h->x = xs[n - 1U];
  if (kind == InputKind::kAngleCounter32) h->last_raw32 = raw_prev;
  h->t_next = t0 + n;
  h->counters.points += n;
  h->counters.samples += n;
  if (h->has_live != 0U) {
    h->live_countdown -= static_cast<std::uint32_t>(n);
    if (h->live_countdown == 0U) {
      rotate_live();
      h->live_countdown = h->live_window;
    }
  }
}

// One level over the points a ring takes from the chunk, at t_first, t_first + d, ...: n of them, ring point
// numbers u0 = t_first / d .. u0 + n - 1.
template <class Source>
void Estimator::block_level(Level& lv, const Ring& ring, const Source& src_pts, std::size_t n, std::uint64_t t_first) {
  const Header* h = header();
  const unsigned vmax = h->max_order;
  const std::uint64_t d = ring.d;
  const std::uint64_t m = lv.lag;  // lag in ring points
  const std::uint64_t t0 = t_first / d;
  // All orders valid from ring point t_full on: every increment starts at or after the barrier, and no
  // missing angle point lies in its span (conservative: any missing point in the span sends it to the
  // per-point path, which checks the points themselves). In time t = u d: start u d - vmax lag d.
  const std::uint64_t span_t = vmax * m * d;
  std::uint64_t need_t = span_t + h->barrier;
  if (h->has_missing != 0U && h->last_missing_t + span_t + 1U > need_t) need_t = h->last_missing_t + span_t + 1U;
  const std::uint64_t t_full = (need_t + d - 1U) / d;  // first ring point at or after need_t
  const std::uint64_t t_end = t0 + n;

  Accumulator* a = acc(0) + static_cast<std::size_t>(&lv - levels()) * vmax;
  // Increments u = ta .. tb - 1 for orders 1..v, in runs where every source x(u - i m) is contiguous, at
  // most kRunMax long. The narrow kernel first unless this level's sums or an earlier run call for the wide one.
  bool wide_runs = wide_first(a, vmax);
  auto runs = [&](std::uint64_t ta, std::uint64_t t_stop, unsigned v) {
    while (ta < t_stop) {
      std::uint64_t tb = src_pts.run_end(ta, t_stop, v, m);
      if (tb - ta > kRunMax) tb = ta + kRunMax;
      const std::int64_t* src[kMaxOrder + 1];
      for (unsigned i = 0; i <= v; ++i) src[i] = src_pts.at(ta - i * m);
      const std::size_t len = static_cast<std::size_t>(tb - ta);
      RunSums rs{};
      bool exact = false;
      if (!wide_runs) {
        run_dispatch<false>(v, src, len, rs);
        exact = rs.bound < kBlockBound;
        wide_runs = !exact;
      }
      if (!exact) {
        run_dispatch<true>(v, src, len, rs);
        exact = rs.bound < kWideBound;
      }
      if (exact) {
        for (unsigned k = 0; k < v; ++k) {
          Accumulator& ak = a[k];
          if (!wide::add(ak.sumsq, run_sumsq(rs, k))) {
            // Would pass 2^128: redo this order per increment so that exactly the overflowing ones drop.
            for (std::size_t j = 0; j < len; ++j) {
              std::int64_t p[kMaxOrder + 1];
              for (unsigned i = 0; i <= v; ++i) p[i] = src[i][j];
              for (unsigned r = 1; r <= k + 1U; ++r) {
                for (unsigned i = 0; i + r <= v; ++i) p[i] -= p[i + 1U];
              }
              if (!accumulate(ak, p[0])) lv.overflow_bits = static_cast<std::uint16_t>(lv.overflow_bits | (1U << k));
            }
            continue;
          }
          (void)wide::add(ak.sum, static_cast<std::int64_t>(rs.s1[k]));
          ak.count += len;
        }
      } else {
        for (std::size_t j = 0; j < len; ++j) {
          std::int64_t p[kMaxOrder + 1];
          for (unsigned i = 0; i <= v; ++i) p[i] = src[i][j];
          accumulate_points(lv, p, v);
        }
      }
      ta = tb;
    }
  };

  // Prefix (start of record, after a gap): fewer orders are valid. With no missing angle point after the
  // barrier, order v is valid from ring point T_v = ceil((v m d + barrier) / d) on, so the prefix is a few
  // segments of constant v. Otherwise per point, with the scalar rules (which check the points themselves).
  if (h->has_missing == 0U || h->last_missing_t < h->barrier) {
    std::uint64_t seg = t0;
    for (unsigned v = 1; v <= vmax && seg < t_end && seg < t_full; ++v) {
      const std::uint64_t next_v = v < vmax ? (static_cast<std::uint64_t>(v + 1U) * m * d + h->barrier + d - 1U) / d : t_full;
      const std::uint64_t stop = next_v < t_end ? next_v : t_end;
      const std::uint64_t from_v = (static_cast<std::uint64_t>(v) * m * d + h->barrier + d - 1U) / d;
      const std::uint64_t from = seg > from_v ? seg : from_v;
      if (from < stop) runs(from, stop, v);
      if (stop > seg) seg = stop;
    }
  } else {
    for (std::uint64_t t = t0; t < t_end && t < t_full; ++t) {
      unsigned v = 0;
      while (v < vmax && static_cast<std::uint64_t>(v + 1U) * m * d + h->barrier <= t * d) ++v;
      if (v == 0U) continue;
      std::int64_t p[kMaxOrder + 1];
      for (unsigned i = 0; i <= v; ++i) {
        p[i] = *src_pts.at(t - i * m);
        if (p[i] == kMissingPoint && static_cast<InputKind>(h->kind) != InputKind::kRateCounts) {
          v = i == 0U ? 0U : i - 1U;
          break;
        }
      }
      if (v != 0U) accumulate_points(lv, p, v);
    }
  }
  runs(t0 > t_full ? t0 : t_full, t_end, vmax);
}

namespace {
// Level updates that tried an order-N increment before point index t_end: T = 0, d, 2d, ... < t_end with
// T >= N m (derived, so no per-ring counter is stored).
std::uint64_t attempts(std::uint64_t t_end, unsigned order, std::uint32_t m, std::uint32_t d) {
  const std::uint64_t first = static_cast<std::uint64_t>(order) * m;
  if (t_end <= first) return 0U;
  return (t_end - 1U - first) / d + 1U;
}
}  // namespace

RawEstimate Estimator::make_estimate(std::size_t level, unsigned order, const Accumulator& a) const {
  const Level& lv = levels()[level];
  RawEstimate e;
  e.order = order;
  e.m = lv.m;
  e.decimation = rings()[lv.ring].d;
  e.count = a.count;
  e.sum = a.sum;
  e.sumsq = a.sumsq;
  e.overflowed = (lv.overflow_bits & (1U << (order - 1U))) != 0U;
  return e;
}

RawEstimate Estimator::cumulative(std::size_t level, unsigned order) const {
  const Header* h = header();
  if (level >= h->level_count || order < 1U || order > h->max_order) return RawEstimate{};
  const Accumulator& a = acc(0)[level * h->max_order + order - 1U];
  RawEstimate e = make_estimate(level, order, a);
  const std::uint64_t tried = attempts(h->t_next, order, e.m, e.decimation);
  e.skipped = tried > a.count ? tried - a.count : 0U;
  return e;
}

RawEstimate Estimator::live(std::size_t level, unsigned order) const {
  const Header* h = header();
  if (h->has_live == 0U) return cumulative(level, order);
  if (level >= h->level_count || order < 1U || order > h->max_order) return RawEstimate{};
  const std::size_t k = level * h->max_order + order - 1U;
  Accumulator d = acc(0)[k];
  const Accumulator& old = acc(2)[k];
  d.count -= old.count;
  // The cumulative sums only grow by whole increments, so these differences cannot fail.
  (void)wide::sub(d.sum, old.sum);
  (void)wide::sub(d.sumsq, old.sumsq);
  RawEstimate e = make_estimate(level, order, d);
  const std::uint64_t tried =
      attempts(h->t_next, order, e.m, e.decimation) - attempts(h->snap_t[1], order, e.m, e.decimation);
  e.skipped = tried > d.count ? tried - d.count : 0U;
  return e;
}

std::size_t Estimator::export_state(void* out, std::size_t out_bytes) const {
  if (base_ == nullptr) return 0;
  const std::size_t n = used_bytes();
  if (out == nullptr || out_bytes < n) return 0;
  std::memcpy(out, base_, n);
  return n;
}

const char* to_string(StateStatus s) {
  switch (s) {
    case StateStatus::kOk: return "ok";
    case StateStatus::kNotReady: return "estimator not configured, or no state bytes";
    case StateStatus::kWrongSize: return "state size differs from this configuration's";
    case StateStatus::kOtherFormat: return "not an estimator state of this layout version (magic, version)";
    case StateStatus::kOtherConfiguration: return "state of another configuration (m ladder, order, overlap, window)";
    case StateStatus::kBadPosition: return "inconsistent positions (point index, barrier, live snapshots, ring heads)";
    case StateStatus::kBadCounters: return "inconsistent counters (samples, points, missing, saturated)";
    case StateStatus::kBadSums: return "inconsistent sums (more increments than formed, live snapshots not nested)";
    case StateStatus::kBadPoints: return "angle points beyond the fast path's bound 2^58 while the state says none is";
  }
  return "unknown status";
}

namespace {
bool u128_le(const wide::U128& a, const wide::U128& b) {
  wide::U128 t = b;
  return wide::sub(t, a);  // b - a without borrow
}
}  // namespace

StateStatus Estimator::check_state(const void* in, std::size_t in_bytes) const {
  if (base_ == nullptr || in == nullptr) return StateStatus::kNotReady;
  const Header* mine = header();
  if (in_bytes != mine->total_bytes || in_bytes < sizeof(Header)) return StateStatus::kWrongSize;
  Header theirs;
  std::memcpy(&theirs, in, sizeof(Header));
  if (theirs.magic != kMagic || theirs.version != kLayoutVersion) return StateStatus::kOtherFormat;
  // Every structural field must equal ours; only counters, sums and positions may differ.
  if (theirs.fingerprint != mine->fingerprint || theirs.kind != mine->kind || theirs.has_live != mine->has_live ||
      theirs.total_bytes != mine->total_bytes || theirs.level_count != mine->level_count ||
      theirs.ring_count != mine->ring_count || theirs.max_order != mine->max_order ||
      theirs.overlap_p != mine->overlap_p || theirs.live_window != mine->live_window ||
      theirs.levels_off != mine->levels_off || theirs.rings_off != mine->rings_off ||
      theirs.ring_levels_off != mine->ring_levels_off || theirs.acc_off != mine->acc_off ||
      theirs.points_off != mine->points_off) {
    return StateStatus::kOtherConfiguration;
  }
  const auto* bytes = static_cast<const unsigned char*>(in);
  if (std::memcmp(bytes + theirs.ring_levels_off, base_ + mine->ring_levels_off, mine->level_count) != 0) {
    return StateStatus::kOtherConfiguration;
  }
  const auto kind = static_cast<InputKind>(theirs.kind);
  const bool rate = kind == InputKind::kRateCounts;
  // Positions.
  if (theirs.have_prev > 1U || theirs.wide > 1U || theirs.has_missing > 1U) return StateStatus::kBadPosition;
  if (theirs.barrier > theirs.t_next || (rate && theirs.t_next == 0U)) return StateStatus::kBadPosition;
  if (theirs.has_missing != 0U && (rate || theirs.last_missing_t >= theirs.t_next)) return StateStatus::kBadPosition;
  if (theirs.has_live != 0U) {
    // Rotations every W points: snap_t[0] = k W (the newest), snap_t[1] = snap_t[0] - W (or both 0), and the
    // countdown is what is left of the current W.
    const std::uint64_t w = theirs.live_window;
    if (theirs.live_countdown == 0U || theirs.live_countdown > w || theirs.snap_t[0] > theirs.t_next ||
        theirs.snap_t[0] % w != 0U || theirs.t_next - theirs.snap_t[0] != w - theirs.live_countdown ||
        !(theirs.snap_t[1] + w == theirs.snap_t[0] || (theirs.snap_t[0] == 0U && theirs.snap_t[1] == 0U))) {
      return StateStatus::kBadPosition;
    }
  }
  const auto* their_levels = reinterpret_cast<const Level*>(bytes + theirs.levels_off);
  const auto* their_rings = reinterpret_cast<const Ring*>(bytes + theirs.rings_off);
  for (std::uint32_t r = 0; r < mine->ring_count; ++r) {
    Ring a{};
    std::memcpy(&a, their_rings + r, sizeof(Ring));
    const Ring& b = rings()[r];
    if (a.d != b.d || a.capacity != b.capacity || a.data_off != b.data_off || a.first_level != b.first_level ||
        a.level_end != b.level_end || a.nested != b.nested) {
      return StateStatus::kOtherConfiguration;
    }
    if (a.head >= a.capacity || a.next_t != (theirs.t_next + a.d - 1U) / a.d * a.d) return StateStatus::kBadPosition;
  }
  // Counters.
  const Counters& c = theirs.counters;
  if (c.points != theirs.t_next || c.samples + (rate ? 1U : 0U) != c.points || c.missing > c.samples ||
      c.saturated > c.samples - c.missing || c.input_overflows > c.samples) {
    return StateStatus::kBadCounters;
  }
  // Sums: no more increments than formed by each set's point index; live snapshots nested in the cumulative sums.
  const std::uint64_t set_t[3] = {theirs.t_next, theirs.snap_t[0], theirs.snap_t[1]};
  const std::size_t sets = theirs.has_live != 0U ? 3U : 1U;
  const std::size_t per_set = static_cast<std::size_t>(theirs.level_count) * theirs.max_order;
  const auto* their_acc = reinterpret_cast<const Accumulator*>(bytes + theirs.acc_off);
  for (std::uint32_t i = 0; i < theirs.level_count; ++i) {
    Level lv{};
    std::memcpy(&lv, their_levels + i, sizeof(Level));
    const Level& b = levels()[i];
    if (lv.m != b.m || lv.lag != b.lag || lv.ring != b.ring) return StateStatus::kOtherConfiguration;
    if ((lv.overflow_bits >> theirs.max_order) != 0U) return StateStatus::kBadSums;
    const std::uint32_t d = rings()[lv.ring].d;
    for (unsigned n = 1; n <= theirs.max_order; ++n) {
      Accumulator prev{};
      for (std::size_t set = 0; set < sets; ++set) {
        Accumulator a{};
        std::memcpy(&a, their_acc + set * per_set + i * theirs.max_order + (n - 1U), sizeof(Accumulator));
        if (a.count > attempts(set_t[set], n, lv.m, d)) return StateStatus::kBadSums;
        if (a.count == 0U && (a.sumsq.lo != 0U || a.sumsq.hi != 0U || a.sum.lo != 0U || a.sum.hi != 0)) return StateStatus::kBadSums;
        if (set > 0U && (a.count > prev.count || !u128_le(a.sumsq, prev.sumsq))) return StateStatus::kBadSums;
        prev = a;
      }
    }
  }
  // Points: the unchecked difference table (wide == 0) needs every history point and the running angle below
  // 2^58 in magnitude; only angle input stores the missing-point marker.
  if (theirs.wide == 0U) {
    auto unsafe = [](std::int64_t x) { return static_cast<std::uint64_t>(x ^ (x >> 63U)) >= kSafeMagnitude; };
    if (kind != InputKind::kAngleCounts && unsafe(theirs.x)) return StateStatus::kBadPoints;
    for (std::uint32_t r = 0; r < mine->ring_count; ++r) {
      const Ring& ring = rings()[r];
      for (std::uint32_t k = 0; k < ring.capacity; ++k) {
        std::int64_t x = 0;
        std::memcpy(&x, bytes + ring.data_off + 8U * k, sizeof(x));
        if (x == kMissingPoint && !rate) continue;
        if (unsafe(x)) return StateStatus::kBadPoints;
      }
    }
  }
  return StateStatus::kOk;
}

bool Estimator::import_state(const void* in, std::size_t in_bytes) {
  if (check_state(in, in_bytes) != StateStatus::kOk) return false;
  std::memcpy(base_, in, in_bytes);
  return true;
}

}  // namespace driftwatch::sf
