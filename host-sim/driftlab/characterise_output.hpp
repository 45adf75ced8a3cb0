// The outputs of driftlab characterise (docs/characterise.md): the text table, the JSON (an array, one object
// per axis), the CSV (one row per axis), Kalibr's imu.yaml and the report directory of Allan-deviation plots.
// The text forms are built in memory so that a failure leaves nothing half-written; write_report writes each
// file complete or not at all (io/output_file.hpp, io/gnuplot.hpp). Host code.
#pragma once

#include <string>
#include <vector>

#include "driftlab/characterise.hpp"

namespace driftwatch::host {

struct OutputContext {
  double rate_hz = 0.0;  // the record's sample rate (imu.yaml update_rate)
};

// A parameter in the unit a datasheet prints it in (IEEE Std 952 for gyros: deg/sqrt(h), deg/h,
// deg/h/sqrt(h); accelerometers: m/s/sqrt(h), mg, m/s/h/sqrt(h)), from SI.
struct ShownUnit {
  double scale;
  const char* unit;
};
enum class Role { kWhite, kFlicker, kWalk, kRamp, kQuant, kBias };
ShownUnit shown_unit(SensorKind kind, Role role);

// The unit sigma(tau) is plotted in: deg/h for gyro input in degrees, else rad/s; mg for input in g or mg,
// else m/s^2.
ShownUnit plot_unit(const AxisResult& a);

std::string text_table(const std::vector<AxisResult>& axes);
std::string json_text(const std::vector<AxisResult>& axes);
std::string csv_text(const std::vector<AxisResult>& axes);

// Kalibr's imu.yaml: gyroscope_noise_density [rad/s/sqrt(Hz)] = N, gyroscope_random_walk [rad/s^2/sqrt(Hz)] = K,
// accelerometer_noise_density [m/s^2/sqrt(Hz)], accelerometer_random_walk [m/s^3/sqrt(Hz)] (the white-noise and
// random-walk amplitudes of the fit: Kalibr's continuous-time sigma_g, sigma_bg with E[n(t)n(t')] =
// sigma^2 delta(t - t'), the two-sided PSD convention of model/components.hpp), update_rate [Hz]. One value per
// key: the largest over the axes that are not a misfit (over all when every axis is). A random walk the fit leaves unresolved is taken from the classic +1/2 line
// (an upper bound, said in a comment). Throws InputError when an amplitude is 0 on every axis.
std::string imu_yaml_text(const std::vector<AxisResult>& axes, const OutputContext& ctx);

// DIR/allan_<k>.dat (tau, sigma, interval; the plot unit), DIR/model_<k>.dat, DIR/plot.gp, DIR/allan_<k>.png per
// axis and DIR/allan_all.png. Throws OutputError / InputError (gnuplot failed: no PNG is left half-made).
void write_report(const std::vector<AxisResult>& axes, const std::string& dir);

}  // namespace driftwatch::host
