// A thin SocketCAN raw socket (Linux): bound by interface name, ID filters, an error-frame filter,
// nanosecond receive timestamps, SO_RXQ_OVFL drop counting, non-blocking I/O for one epoll loop.
//
// Interface events (Linux net/can/raw.c, raw_notify()):
//  - interface down (NETDEV_DOWN): one recv fails with ENETDOWN, the socket stays bound and receives
//    again after "ip link set up". We report kDown and keep the socket.
//  - interface removed (NETDEV_UNREGISTER): ENODEV, the socket is unbound. We report kGone and close it;
//    the owner calls reopen() with backoff until the interface is back (CanLink below does that).
//  - transmit queue full (ENOBUFS, e.g. bus-off or no ACK): the frame is counted in tx_no_buffers and
//    dropped; we never spin on it.
// Error frames: only the classes in `error_mask` reach us (default: bus-off, controller, restarted; not
// bus errors, which may flood).
//
// Costs: one recvmsg or one send per call; no heap after open().
#pragma once

#include <cstddef>
#include <cstdint>

namespace driftwatch::hal {

inline constexpr std::size_t kMaxCanFilters = 16;
inline constexpr std::size_t kIfNameBytes = 16;  // IFNAMSIZ

// Error classes (linux/can/error.h values; repeated here so callers need no kernel header).
inline constexpr std::uint32_t kCanErrTxTimeout = 0x001U;
inline constexpr std::uint32_t kCanErrCrtl = 0x004U;
inline constexpr std::uint32_t kCanErrBusOff = 0x040U;
inline constexpr std::uint32_t kCanErrBusError = 0x080U;
inline constexpr std::uint32_t kCanErrRestarted = 0x100U;
inline constexpr std::uint32_t kDefaultErrorMask = kCanErrBusOff | kCanErrCrtl | kCanErrRestarted;
// data[1] bits of a CAN_ERR_CRTL frame.
inline constexpr std::uint8_t kCanErrCrtlRxOverflow = 0x01U;
inline constexpr std::uint8_t kCanErrCrtlTxOverflow = 0x02U;
inline constexpr std::uint8_t kCanErrCrtlRxWarning = 0x04U;
inline constexpr std::uint8_t kCanErrCrtlTxWarning = 0x08U;
inline constexpr std::uint8_t kCanErrCrtlRxPassive = 0x10U;
inline constexpr std::uint8_t kCanErrCrtlTxPassive = 0x20U;
inline constexpr std::uint8_t kCanErrCrtlActive = 0x40U;

// A classic CAN frame as it crosses the HAL (id without flag bits).
struct CanRx {
  std::uint32_t id = 0;         // 11 or 29 bits; for an error frame: the error class bits
  bool extended = false;
  bool error_frame = false;     // CAN_ERR_FLAG was set
  bool rtr = false;
  std::uint8_t dlc = 0;         // 0..8
  std::uint8_t data[8] = {};
  std::int64_t rx_time_ns = 0;  // kernel software receive stamp, CLOCK_REALTIME, ns since the epoch
};

// A frame to send.
struct CanTx {
  std::uint32_t id = 0;
  bool extended = false;
  std::uint8_t dlc = 0;
  std::uint8_t data[8] = {};
};

struct CanFilter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;  // bits of `id` that must match
  bool extended = false;   // match only extended (true) or only standard (false) frames
};

enum class CanStatus : std::uint8_t {
  kOk = 0,
  kWouldBlock,  // nothing to read / cannot send now (non-blocking)
  kDown,        // ENETDOWN: interface down, socket kept
  kGone,        // ENODEV / ENXIO: interface removed, socket closed; reopen()
  kNoBuffers,   // ENOBUFS on send: counted, frame dropped
  kNotOpen,     // no socket (after kGone, before a successful reopen)
  kError,       // anything else; errno_value() says what
};

const char* to_string(CanStatus s);

struct CanCounters {
  std::uint64_t rx_frames = 0;      // data frames received
  std::uint64_t rx_error_frames = 0;
  std::uint64_t rx_dropped = 0;     // frames the kernel dropped for this socket (SO_RXQ_OVFL)
  std::uint64_t rx_oversize = 0;    // reads that were not one classic frame (ignored)
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_no_buffers = 0;  // ENOBUFS
  std::uint64_t tx_failed = 0;      // other send errors (down, gone)
  std::uint64_t down_events = 0;    // ENETDOWN seen
  std::uint64_t gone_events = 0;    // ENODEV seen
  std::uint64_t reopens = 0;        // successful reopen() after kGone
};

struct CanSocketConfig {
  char ifname[kIfNameBytes] = {};
  CanFilter filters[kMaxCanFilters] = {};
  std::size_t filter_count = 0;      // 0: receive every data frame
  std::uint32_t error_mask = kDefaultErrorMask;  // 0: no error frames
  bool receive_own = false;          // CAN_RAW_RECV_OWN_MSGS
  bool loopback = true;              // CAN_RAW_LOOPBACK (other sockets on this host see our frames)
  int rcvbuf_bytes = 0;              // 0: kernel default; else SO_RCVBUF (doubled by the kernel)
};

class CanSocket {
 public:
  CanSocket() = default;
  ~CanSocket();
  CanSocket(const CanSocket&) = delete;
  CanSocket& operator=(const CanSocket&) = delete;

  // Creates, configures and binds the socket. kError with errno_value() on failure (e.g. ENODEV: no such
  // interface, EAFNOSUPPORT: kernel without CAN).
  CanStatus open(const CanSocketConfig& config);
  // Re-creates the socket with the last configuration (after kGone).
  CanStatus reopen();
  void close();
  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  int errno_value() const { return errno_; }
  const CanSocketConfig& config() const { return config_; }

  // One frame, non-blocking. kOk fills `out`.
  CanStatus receive(CanRx& out);
  // Up to `capacity` frames in one recvmmsg (kMaxBatch at most); `got` says how many. kOk when got > 0,
  // kWouldBlock when none was queued, otherwise the error (frames before it are still returned).
  static constexpr std::size_t kMaxBatch = 64;
  CanStatus receive_batch(CanRx* out, std::size_t capacity, std::size_t& got);
  // One classic frame, non-blocking.
  CanStatus send(std::uint32_t id, bool extended, const std::uint8_t* data, std::uint8_t dlc);

  // Up to kMaxBatch frames in one sendmmsg; `sent` says how many went (in order). kOk when all went,
  // kNoBuffers when the queue filled part way (counted once), else the error.
  CanStatus send_batch(const CanTx* frames, std::size_t n, std::size_t& sent);

  const CanCounters& counters() const { return counters_; }

 private:
  CanStatus classify_errno(int e);
  bool take(const void* frame, const void* msghdr_ptr, CanRx& out);

  int fd_ = -1;
  int errno_ = 0;
  std::uint32_t last_dropcount_ = 0;
  CanSocketConfig config_{};
  CanCounters counters_{};
};

// Reopen policy after an interface disappeared: exponential backoff from `min` to `max`.
struct Backoff {
  std::int64_t min_ns = 100'000'000;   // 100 ms
  std::int64_t max_ns = 1'000'000'000; // 1 s: a re-created CAN interface is usually back within a second
  std::int64_t current_ns = 0;
  std::int64_t next_try_ns = 0;

  void arm(std::int64_t now_ns) {
    current_ns = current_ns == 0 ? min_ns : (current_ns * 2 > max_ns ? max_ns : current_ns * 2);
    next_try_ns = now_ns + current_ns;
  }
  void reset() { current_ns = 0; next_try_ns = 0; }
  bool due(std::int64_t now_ns) const { return now_ns >= next_try_ns; }
};

// Monotonic clock reading in ns (for timers and backoff; never mixed with rx_time_ns).
std::int64_t monotonic_ns();
// Copies a name into a CanSocketConfig ifname; false if it does not fit.
bool set_ifname(CanSocketConfig& config, const char* name);

}  // namespace driftwatch::hal
