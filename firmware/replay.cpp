#include "replay.hpp"

#include <cstring>
#include <istream>
#include <ostream>
#include <string_view>
#include <vector>

#include "candump.hpp"
#include "monitor.hpp"
#include "monitor/period.hpp"
#include "monitor/replay_ticks.hpp"
#include "protocol/pgn.hpp"

namespace driftwatch::firmware {

InputFilter input_filter(const DaemonConfig& config) {
  // PDU2 PGNs sit in id bits 8..25 (J1939-21); priority (26..28) and source address (0..7) are free.
  if (config.input == InputFormat::kNativeRate) return InputFilter{protocol::kPgnNativeRate << 8, 0x03FFFC00U};  // 0xFF10..0xFF13
  return InputFilter{protocol::kPgnAri << 8, 0x03FFFF00U};
}

bool passes(const InputFilter& f, std::uint32_t id, bool extended, bool rtr) {
  return extended && !rtr && ((id ^ f.id) & f.mask & 0x1FFFFFFFU) == 0U;
}

namespace {
// The lines of a stream through one buffer, read in place: most of them by hal::parse_candump_repeat() straight
// from the buffer (the bytes in hand, at least kAhead of them unless the input ends), the others split off
// without their newline (the last one also without) for hal::parse_candump_line(). std::getline into a string
// cost more than parsing the line.
class LineReader {
 public:
  static constexpr std::size_t kAhead = hal::CandumpRecord::Repeat::kIfaceMax + 47U;  // the longest repeat line
  explicit LineReader(std::istream& in) : in_(in), buf_(std::size_t{1} << 16) {}
  const char* begin() {
    if (end_ - pos_ < kAhead && !eof_) refill();
    return buf_.data() + pos_;
  }
  const char* end() const { return buf_.data() + end_; }
  void skip(std::size_t n) { pos_ += n; }
  bool next(std::string_view& line) {
    for (;;) {
      const char* const start = buf_.data() + pos_;
      const auto* nl = static_cast<const char*>(std::memchr(start, '\n', end_ - pos_));
      if (nl != nullptr) {
        const auto n = static_cast<std::size_t>(nl - start);
        line = std::string_view(start, n);
        pos_ += n + 1U;
        return true;
      }
      if (eof_) {
        if (pos_ == end_) return false;
        line = std::string_view(start, end_ - pos_);
        pos_ = end_;
        return true;
      }
      if (pos_ == 0U && end_ == buf_.size()) buf_.resize(buf_.size() * 2U);  // a line longer than the buffer
      refill();
    }
  }

 private:
  // The bytes not yet taken to the front, then as many more as the buffer holds.
  void refill() {
    std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
    end_ -= pos_;
    pos_ = 0;
    in_.read(buf_.data() + end_, static_cast<std::streamsize>(buf_.size() - end_));
    end_ += static_cast<std::size_t>(in_.gcount());
    if (!in_) eof_ = true;  // end of input (or a read error: the caller checks bad())
  }

  std::istream& in_;
  std::vector<char> buf_;
  std::size_t pos_ = 0;
  std::size_t end_ = 0;
  bool eof_ = false;
};
// The frames from `f` on that share its time, into the monitor (those the receive filter passes); returns the
// first frame of another time or `end`. Its own loop: the replay's other state stays out of its registers.
const hal::CandumpFrame* replay_same_time(Monitor& monitor, const hal::CandumpFrame* f, const hal::CandumpFrame* end,
                                          const InputFilter filter) {
  const std::uint64_t t = f->time_ns;
  do {
    if (passes(filter, f->frame.id, true, false)) monitor.on_frame(f->frame, static_cast<std::int64_t>(t));
  } while (++f != end && f->time_ns == t);
  return f;
}
}  // namespace

int replay_candump(const DaemonConfig& config, const model::Params& reference, const ReferenceQuality* quality,
                   std::istream& log, const std::string& log_name, std::ostream& out, std::ostream& err) {
  std::int64_t now_ns = 0;
  // The output lines gather in one buffer, written in large pieces (an ostream insertion per line cost more
  // than formatting it).
  std::vector<char> text(std::size_t{1} << 16);
  std::size_t text_n = 0;
  auto flush_text = [&]() {
    out.write(text.data(), static_cast<std::streamsize>(text_n));
    text_n = 0;
  };
  const std::size_t line_max = hal::kCandumpLineMax + config.iface.size() + 1U;
  Monitor monitor;
  const std::string ierr = monitor.init(config, reference, [&](const protocol::CanFrame& f) {
    if (text.size() - text_n < line_max) flush_text();
    const auto t_ns = static_cast<std::uint64_t>(now_ns);
    const std::size_t n = hal::format_candump(t_ns / 1'000'000'000U, static_cast<std::uint32_t>(t_ns % 1'000'000'000U / 1000U),
                                              config.iface, f, false, text.data() + text_n, text.size() - text_n);
    text_n += n;
    text[text_n++] = '\n';
  }, quality);
  if (!ierr.empty()) {
    err << "driftwatch: config: " << ierr << '\n';
    return 1;
  }
  const InputFilter filter = input_filter(config);
  monitor::ReplayTicks ticks(monitor::period_ns(config.tick_period_s));
  std::int64_t last_ns = -1;
  auto tick = [&](std::int64_t t) {
    now_ns = t;
    monitor.tick(t);
    for (const std::string& event : monitor.take_log()) err << "driftwatch: [" << t / 1'000'000 << " ms] " << event << '\n';
  };
  LineReader reader(log);
  std::string_view line;
  std::uint64_t line_no = 0;
  hal::CandumpRecord r;  // outside the loop: its interface name's buffer is reused line after line
  std::string why;
  // The frames before a bad line have been replayed: their output is written before the message.
  auto stop = [&]() -> std::ostream& {
    flush_text();
    out.flush();
    return err;
  };
  // A line stamped other than the line before: the time order, then the ticks due before it.
  auto new_time = [&](std::int64_t t) {
    if (t < last_ns) {
      stop() << "driftwatch: " << log_name << ":" << line_no << ": timestamp " << t / 1'000'000'000 << "."
          << t % 1'000'000'000 / 1000 << " is earlier than the previous line's (the replay needs the log in time order)\n";
      return false;
    }
    last_ns = t;
    ticks.before_frame(t, tick);
    return true;
  };
  std::vector<hal::CandumpFrame> batch(256);
  for (;;) {
    // The lines that repeat the kept fields (most of a log) in place, a batch at a time; their seconds were
    // checked on the line that set them, and they are extended data frames.
    const char* at = reader.begin();
    const char* const from = at;
    const std::size_t got = hal::parse_candump_repeats(at, reader.end(), r, batch.data(), batch.size());
    if (got != 0U) {
      reader.skip(static_cast<std::size_t>(at - from));
      const std::uint64_t first_line = line_no + 1U;
      const hal::CandumpFrame* f = batch.data();
      const hal::CandumpFrame* const batch_end = f + got;
      while (f != batch_end) {
        const auto t = static_cast<std::int64_t>(f->time_ns);
        if (t != last_ns) {
          line_no = first_line + static_cast<std::uint64_t>(f - batch.data());
          if (!new_time(t)) return 1;
        }
        now_ns = t;
        f = replay_same_time(monitor, f, batch_end, filter);
      }
      line_no = first_line + got - 1U;
      continue;
    }
    if (!reader.next(line)) break;
    ++line_no;
    if (line.empty() || (line.size() == 1U && line[0] == '\r')) continue;
    if (!hal::parse_candump_line(line, r, why)) {
      stop() << "driftwatch: " << log_name << ":" << line_no << ": " << why << '\n';
      return 1;
    }
    if (r.sec > 9'000'000'000ULL) {
      stop() << "driftwatch: " << log_name << ":" << line_no << ": timestamp beyond 9e9 s\n";
      return 1;
    }
    const auto t = static_cast<std::int64_t>(r.sec) * 1'000'000'000 + static_cast<std::int64_t>(r.usec) * 1000;
    if (t != last_ns && !new_time(t)) return 1;
    if (!passes(filter, r.frame.id, r.frame.extended, r.rtr)) continue;
    now_ns = t;
    monitor.on_frame(r.frame, t);
  }
  if (log.bad()) {
    stop() << "driftwatch: " << log_name << ": read error after line " << line_no << '\n';
    return 1;
  }
  ticks.finish(tick);
  flush_text();
  out.flush();
  err << monitor.status_text();
  return out ? 0 : 1;
}

}  // namespace driftwatch::firmware
