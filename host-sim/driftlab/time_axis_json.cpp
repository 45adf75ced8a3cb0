#include "driftlab/time_axis_json.hpp"

namespace driftwatch::host {

nlohmann::ordered_json time_axis_json(const io::TimeAxis& axis) {
  return {{"column", axis.column},
          {"unit", axis.unit},
          {"unit_from", axis.unit_from},
          {"timestamps", axis.rows},
          {"rate_hz", axis.rate_hz},
          {"tau0_s", axis.tau0_s},
          {"nominal_interval_s", axis.nominal_s},
          {"gaps", axis.gaps},
          {"missing_inserted", axis.missing_inserted},
          {"longest_gap_s", axis.longest_gap_s},
          {"jitter_rms_s", axis.jitter_rms_s},
          {"jitter_max_s", axis.jitter_max_s},
          {"timestamp_lsb_s", axis.time_lsb_s},
          {"gap_rule", "interval of k = round(dt / median interval) >= 2 periods: k - 1 missing samples inserted, "
                       "never interpolated"}};
}

}  // namespace driftwatch::host
