// HAL pieces that can be checked without a CAN kernel: the reopen backoff, and a socket that cannot be opened
// reporting why (no AF_CAN on the host: EAFNOSUPPORT; a CAN kernel without the interface: ENODEV).
#include <catch2/catch.hpp>

#include <cerrno>

#include "can_socket.hpp"

using namespace driftwatch::hal;

TEST_CASE("reopen backoff doubles from min to max and resets", "[hal]") {
  Backoff b;
  b.arm(0);
  CHECK(b.next_try_ns == b.min_ns);
  CHECK_FALSE(b.due(b.min_ns - 1));
  CHECK(b.due(b.min_ns));
  std::int64_t last = b.current_ns;
  for (int i = 0; i < 20; ++i) {
    b.arm(0);
    CHECK(b.current_ns >= last);
    CHECK(b.current_ns <= b.max_ns);
    last = b.current_ns;
  }
  CHECK(b.current_ns == b.max_ns);
  b.reset();
  b.arm(1000);
  CHECK(b.next_try_ns == 1000 + b.min_ns);
}

TEST_CASE("interface names longer than IFNAMSIZ - 1 are refused", "[hal]") {
  CanSocketConfig c;
  CHECK(set_ifname(c, "vcan0"));
  CHECK_FALSE(set_ifname(c, "an_interface_name_too_long"));
  CHECK_FALSE(set_ifname(c, ""));
}

TEST_CASE("a CAN socket that cannot be opened says why and stays closed", "[hal]") {
  CanSocketConfig c;
  REQUIRE(set_ifname(c, "dwnosuch0"));
  CanSocket s;
  const CanStatus st = s.open(c);
  CHECK(st != CanStatus::kOk);
  CHECK_FALSE(s.is_open());
  CAPTURE(s.errno_value());
  CHECK((s.errno_value() == EAFNOSUPPORT || s.errno_value() == ENODEV));
  CanRx rx;
  CHECK(s.receive(rx) == CanStatus::kNotOpen);
  CHECK(s.send(0x123, false, nullptr, 0) == CanStatus::kNotOpen);
  CHECK(s.counters().tx_failed == 1U);
}
