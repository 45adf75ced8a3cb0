// The 128-bit arithmetic of core/fixed (wide_int.hpp's accumulators, wide_arith.hpp's whole-number
// operations) against independent computations: on every target the test's own exact 256-bit integers on
// 32-bit limbs (exact_int256.hpp, no code shared with core/fixed), so armhf, which has no __int128 and runs
// the portable path, proves it too; and where the compiler has unsigned __int128, that type and the
// native path as well.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <random>

#include "exact_int256.hpp"
#include "fixed/wide_arith.hpp"
#include "fixed/wide_int.hpp"

namespace w = driftwatch::wide;
using driftwatch::testing::Int256;

namespace {

Int256 exact(w::U128 v) { return Int256::from_words(v.lo, v.hi); }
Int256 exact(w::I128 v) { return Int256::from_signed_words(v.lo, v.hi); }
Int256 abs_of(const Int256& v) { return v.negative() ? -v : v; }
int sign_of(const Int256& v) { return v.negative() ? -1 : (v.is_zero() ? 0 : 1); }

// Random operands biased towards the edges: full words, short ones, all ones, tiny.
struct Picker {
  std::mt19937_64 rng;
  std::uint64_t word() {
    switch (rng() % 4) {
      case 0: return rng();
      case 1: return rng() >> (rng() % 64);
      case 2: return ~std::uint64_t{0} - (rng() % 3);
      default: return rng() % 5;
    }
  }
  // A 128-bit pattern, sometimes shortened to a random bit length so that products can fit.
  w::U128 u128() {
    w::U128 v{word(), word()};
    if (rng() % 2 == 0) v = w::shift_right(v, static_cast<unsigned>(rng() % 128));
    return v;
  }
  w::I128 i128() {
    const w::U128 v = u128();
    const bool flip = rng() % 2 == 0;  // negative values of every length, not only long ones
    const w::U128 b = flip ? w::U128{~v.lo, ~v.hi} : v;
    return w::I128{b.lo, static_cast<std::int64_t>(b.hi)};
  }
};

// The exact integer value of an integral long double in [0, 2^129), as limbs: peel off 32 bits at a time
// (division by a power of two, floor and the subtraction of the peeled part are all exact).
Int256 exact_of(long double r) {
  Int256 out;
  for (int i = 4; i >= 0; --i) {
    const long double scale = std::ldexp(1.0L, 32 * i);
    const long double c = std::floor(r / scale);
    out.limb[i] = static_cast<std::uint32_t>(c);
    r -= c * scale;
  }
  return out;
}

// r is v rounded to nearest, ties to even: no neighbouring long double is closer.
void check_rounded(w::U128 v, long double r) {
  const Int256 x = exact(v);
  const Int256 at = exact_of(r);
  const Int256 up = exact_of(std::nextafter(r, std::numeric_limits<long double>::infinity()));
  const Int256 down = exact_of(std::nextafter(r, 0.0L));
  const Int256 d = abs_of(x - at);
  CAPTURE(x, at, up, down);
  REQUIRE(d <= abs_of(x - up));
  REQUIRE(d <= abs_of(x - down));
  if (!d.is_zero() && (d == abs_of(x - up) || d == abs_of(x - down))) {
    int e = 0;
    const long double mant = std::ldexp(std::frexp(r, &e), std::numeric_limits<long double>::digits);
    REQUIRE(std::fmod(mant, 2.0L) == 0.0L);  // the tie went to the even mantissa
  }
}

#if defined(__SIZEOF_INT128__)
__extension__ typedef unsigned __int128 u128_t;
__extension__ typedef __int128 i128_t;
u128_t u(w::U128 v) { return (static_cast<u128_t>(v.hi) << 64) | v.lo; }
i128_t s(w::I128 v) { return static_cast<i128_t>((static_cast<u128_t>(static_cast<std::uint64_t>(v.hi)) << 64) | v.lo); }
#endif

}  // namespace

TEST_CASE("128-bit multiply, add, subtract agree with exact limb arithmetic, overflow verdicts included", "[wide][property]") {
  const std::uint64_t seed = GENERATE(1ULL, 77ULL, 12345ULL);
  INFO("seed " << seed << ", selected path " << (w::kUsesNativeInt128 ? "native" : "portable"));
  Picker pick{std::mt19937_64(seed)};
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t a = pick.word();
    const std::uint64_t b = pick.word();
    const Int256 ab = Int256::from_u64(a) * Int256::from_u64(b);
    REQUIRE(exact(w::portable::mul(a, b)) == ab);
    REQUIRE(exact(w::mul(a, b)) == ab);

    const w::U128 x = pick.u128();
    const w::U128 y = pick.u128();
    const Int256 sum = exact(x) + exact(y);
    const Int256 diff = exact(x) - exact(y);
    for (int path = 0; path < 2; ++path) {
      CAPTURE(path);  // 0: portable, 1: the selected one (native on x86-64/aarch64)
      w::U128 p = x;
      const bool ok_add = path == 0 ? w::portable::add(p, y) : w::add(p, y);
      REQUIRE(ok_add == sum.fits_u128());
      REQUIRE(exact(p) == (ok_add ? sum : exact(x)));  // unchanged on overflow
      p = x;
      const bool ok_sub = path == 0 ? w::portable::sub(p, y) : w::sub(p, y);
      REQUIRE(ok_sub == !diff.negative());
      REQUIRE(exact(p) == (ok_sub ? diff : exact(x)));
    }

    const w::I128 sx = pick.i128();
    const w::I128 sy = pick.i128();
    const auto v = static_cast<std::int64_t>(pick.word());
    const Int256 ssum = exact(sx) + Int256::from_i64(v);
    const Int256 sdiff = exact(sx) - exact(sy);
    for (int path = 0; path < 2; ++path) {
      CAPTURE(path);
      w::I128 q = sx;
      const bool ok_add = path == 0 ? w::portable::add(q, v) : w::add(q, v);
      REQUIRE(ok_add == ssum.fits_i128());
      REQUIRE(exact(q) == (ok_add ? ssum : exact(sx)));
      q = sx;
      const bool ok_sub = path == 0 ? w::portable::sub(q, sy) : w::sub(q, sy);
      REQUIRE(ok_sub == sdiff.fits_i128());
      REQUIRE(exact(q) == (ok_sub ? sdiff : exact(sx)));
    }
  }
}

#if defined(__SIZEOF_INT128__)
TEST_CASE("portable 128-bit multiply, add, subtract agree with __int128 and the native path", "[wide][property]") {
  const std::uint64_t seed = GENERATE(1ULL, 77ULL, 12345ULL);
  INFO("seed " << seed);
  Picker pick{std::mt19937_64(seed)};
  for (int i = 0; i < 20000; ++i) {
    const std::uint64_t a = pick.word();
    const std::uint64_t b = pick.word();
    REQUIRE(u(w::portable::mul(a, b)) == static_cast<u128_t>(a) * b);

    const w::U128 x{pick.word(), pick.word()};
    const w::U128 y{pick.word(), pick.word()};
    w::U128 p = x;
    w::U128 q = x;
    const bool ok_p = w::portable::add(p, y);
    const bool ok_q = w::native::add(q, y);
    REQUIRE(ok_p == ok_q);
    REQUIRE(p == q);
    REQUIRE(ok_p == (u(x) + u(y) >= u(x)));
    p = x;
    q = x;
    REQUIRE(w::portable::sub(p, y) == w::native::sub(q, y));
    REQUIRE(p == q);

    const w::I128 sx{pick.word(), static_cast<std::int64_t>(pick.word())};
    const auto v = static_cast<std::int64_t>(pick.word());
    w::I128 sp = sx;
    w::I128 sq = sx;
    const bool ok_s = w::portable::add(sp, v);
    REQUIRE(ok_s == w::native::add(sq, v));
    REQUIRE(sp == sq);
    if (ok_s) REQUIRE(s(sp) == s(sx) + v);
    const w::I128 sy{pick.word(), static_cast<std::int64_t>(pick.word())};
    sp = sx;
    sq = sx;
    REQUIRE(w::portable::sub(sp, sy) == w::native::sub(sq, sy));
    REQUIRE(sp == sq);
  }
}
#endif

TEST_CASE("whole-number 128-bit operations agree with exact limb arithmetic", "[wide][property]") {
  const std::uint64_t seed = GENERATE(3ULL, 99ULL, 4242ULL);
  INFO("seed " << seed);
  Picker pick{std::mt19937_64(seed)};
  const w::I128 sentinel{0x5A5AU, 0x5A5A};
  for (int i = 0; i < 20000; ++i) {
    const w::U128 x = pick.u128();
    const w::U128 y = pick.u128();
    const w::I128 sx = pick.i128();
    const w::I128 sy = pick.i128();
    CAPTURE(exact(x), exact(y), exact(sx), exact(sy));

    REQUIRE(w::compare(x, y) == sign_of(exact(x) - exact(y)));
    REQUIRE(w::compare(sx, sy) == sign_of(exact(sx) - exact(sy)));
    REQUIRE(w::is_negative(sx) == exact(sx).negative());
    REQUIRE(exact(w::magnitude(sx)) == abs_of(exact(sx)));
    REQUIRE(exact(w::negate_bits(x)) == Int256::from_words((-exact(x)).word(0), (-exact(x)).word(1)));  // mod 2^128
    w::I128 n = sx;
    const bool ok_neg = w::negate(n);
    REQUIRE(ok_neg == (-exact(sx)).fits_i128());
    REQUIRE(exact(n) == (ok_neg ? -exact(sx) : exact(sx)));

    w::I128 acc = sx;
    const bool ok_add = w::checked_add(acc, sy);
    REQUIRE(ok_add == (exact(sx) + exact(sy)).fits_i128());
    REQUIRE(exact(acc) == (ok_add ? exact(sx) + exact(sy) : exact(sx)));
    acc = sx;
    const bool ok_sub = w::checked_sub(acc, sy);
    REQUIRE(ok_sub == (exact(sx) - exact(sy)).fits_i128());
    REQUIRE(exact(acc) == (ok_sub ? exact(sx) - exact(sy) : exact(sx)));

    w::I128 sp = sentinel;
    const Int256 sprod = exact(sx) * exact(sy);
    const bool ok_smul = w::checked_mul(sp, sx, sy);
    REQUIRE(ok_smul == sprod.fits_i128());
    REQUIRE(exact(sp) == (ok_smul ? sprod : exact(sentinel)));
    w::U128 up{0x5A5AU, 0x5A5AU};
    const w::U128 up_before = up;
    const Int256 uprod = exact(x) * exact(y);
    const bool ok_umul = w::checked_mul(up, x, y);
    REQUIRE(ok_umul == uprod.fits_u128());
    REQUIRE(exact(up) == (ok_umul ? uprod : exact(up_before)));

    const auto sh = static_cast<unsigned>(pick.rng() % 128);
    const Int256 pow2 = sh >= 64U ? Int256::from_words(0, std::uint64_t{1} << (sh - 64U))
                                  : Int256::from_u64(std::uint64_t{1} << sh);
    const Int256 rest = exact(x) - exact(w::shift_right(x, sh)) * pow2;  // floor(x / 2^sh): 0 <= rest < 2^sh
    REQUIRE_FALSE(rest.negative());
    REQUIRE(rest < pow2);

    const std::uint64_t d = pick.word() | (pick.rng() % 2 == 0 ? 1U : 0U);
    if (d != 0U) {
      std::uint64_t r = 0;
      const w::U128 q = w::divmod(x, d, r);
      REQUIRE(exact(q) * Int256::from_u64(d) + Int256::from_u64(r) == exact(x));
      REQUIRE(r < d);
#if defined(__SIZEOF_INT128__)
      REQUIRE(u(q) == u(x) / d);
#endif
    }

    const long double lx = w::to_long_double(x);
    check_rounded(x, lx);
    const long double lsx = w::to_long_double(sx);
    REQUIRE(lsx == (w::is_negative(sx) ? -w::to_long_double(w::magnitude(sx)) : w::to_long_double(w::magnitude(sx))));
#if defined(__SIZEOF_INT128__)
    REQUIRE(lx == static_cast<long double>(u(x)));  // the compiler's own conversion, correctly rounded
    REQUIRE(lsx == static_cast<long double>(s(sx)));
#endif

    const auto v = static_cast<std::int64_t>(pick.word());
    REQUIRE(exact(w::from_int64(v)) == Int256::from_i64(v));
    const w::U128 small{x.lo, x.hi >> 1U};
    REQUIRE(exact(w::from_unsigned(small)) == exact(small));
  }
}

TEST_CASE("128-bit edge cases: carries, INT64_MIN and -2^127 magnitudes, overflow leaves the value unchanged", "[wide]") {
  REQUIRE(w::magnitude(INT64_MIN) == (std::uint64_t{1} << 63));
  REQUIRE(w::magnitude(-5) == 5U);
  w::U128 a{~std::uint64_t{0}, 0};
  REQUIRE(w::portable::add(a, w::U128{1, 0}));
  REQUIRE(a == w::U128{0, 1});
  w::U128 top{~std::uint64_t{0}, ~std::uint64_t{0}};
  const w::U128 before = top;
  REQUIRE_FALSE(w::portable::add(top, w::U128{1, 0}));
  REQUIRE(top == before);
  w::I128 m{0, INT64_MIN};
  REQUIRE_FALSE(w::portable::add(m, -1));
  REQUIRE(m == w::I128{0, INT64_MIN});
  REQUIRE(w::to_double(w::I128{~std::uint64_t{0}, -1}) == -1.0);
  REQUIRE(w::to_double(w::U128{0, 1}) == 18446744073709551616.0);

  // -2^127: magnitude 2^127, no negation, and the products at the signed boundary.
  const w::I128 min{0, INT64_MIN};
  REQUIRE(w::magnitude(min) == w::U128{0, std::uint64_t{1} << 63});
  w::I128 n = min;
  REQUIRE_FALSE(w::negate(n));
  REQUIRE(n == min);
  w::I128 p{};
  const w::I128 two63{std::uint64_t{1} << 63, 0};
  const w::I128 two64{0, 1};
  REQUIRE(w::checked_mul(p, two63, w::I128{0, -1}));  // 2^63 * -2^64 = -2^127 fits
  REQUIRE(p == min);
  REQUIRE_FALSE(w::checked_mul(p, two63, two64));     // +2^127 does not
  REQUIRE(p == min);
  std::uint64_t r = 7;
  REQUIRE(w::divmod(w::U128{5, 0}, 1, r) == w::U128{5, 0});
  REQUIRE(r == 0U);
  REQUIRE(w::divmod(w::U128{~std::uint64_t{0}, ~std::uint64_t{0}}, ~std::uint64_t{0}, r) == w::U128{1, 1});
  REQUIRE(r == 0U);
  REQUIRE(w::bit_length(0) == 0U);
  REQUIRE(w::bit_length(1) == 1U);
  REQUIRE(w::bit_length(~std::uint64_t{0}) == 64U);
  // Ties above 2^127, where half an ulp is 2^b: 2^127 + 2^b goes down to the even 2^127, 2^127 + 3 2^b up to
  // the even 2^127 + 4 2^b.
  constexpr unsigned kDigits = std::numeric_limits<long double>::digits;
  if (kDigits < 127U) {
    const unsigned b = 127U - kDigits;
    auto at = [b](std::uint64_t k) {  // 2^127 + k 2^b, k < 4
      const w::U128 kb = b >= 64U ? w::U128{0, k << (b - 64U)} : w::U128{k << b, b == 0U ? 0U : k >> (64U - b)};
      return w::U128{kb.lo, kb.hi + (std::uint64_t{1} << 63)};
    };
    REQUIRE(w::to_long_double(at(1)) == std::ldexp(1.0L, 127));
    REQUIRE(w::to_long_double(at(3)) == std::ldexp(1.0L, 127) + std::ldexp(4.0L, static_cast<int>(b)));
    check_rounded(at(1), w::to_long_double(at(1)));
    check_rounded(at(3), w::to_long_double(at(3)));
  }
}
