#include "nav/navigator.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace rins::nav {

Navigator::Navigator(const NavState& initial, const models::ImuSample& first,
                     const models::ImuParameters& calibration, const VerticalChannel& vertical)
    : compensator_(calibration), strapdown_(initial, vertical), t_last_(first.t) {
  diff_.push(first.t, first.enc_x, first.enc_z, enc_);
}

namespace {
bool finite(const models::ImuSample& s) {
  return std::isfinite(s.t) && s.dtheta.allFinite() && s.dvel.allFinite() && std::isfinite(s.enc_x) &&
         std::isfinite(s.enc_z);
}
}  // namespace

bool Navigator::acceptable(const models::ImuSample& s) const noexcept { return finite(s) && s.t > t_last_; }

void Navigator::push(const models::ImuSample& s) {
  if (!finite(s)) throw std::invalid_argument("navigator: sample at t = " + std::to_string(s.t) + " has a non-finite value");
  if (!(s.t > t_last_))
    throw std::invalid_argument("navigator: time does not increase (" + std::to_string(s.t) +
                                " after " + std::to_string(t_last_) + ")");
  advance(s);
}

void Navigator::advance(const models::ImuSample& s) noexcept {
  const double dt = s.t - t_last_;
  diff_.push(s.t, s.enc_x, s.enc_z, enc_);
  motion_ = interval_motion(enc_, strapdown_.w_ie_s());
  compensator_.apply(s.t, dt, s.dtheta, s.dvel, motion_, last_);
  strapdown_.update(last_);
  t_last_ = s.t;
}

Navigator::Snapshot Navigator::snapshot() const {
  return {compensator_.calibration(), strapdown_.snapshot(), diff_.snapshot(), enc_, motion_, last_, t_last_};
}

void Navigator::restore(const Snapshot& s) {
  compensator_.set_calibration(s.calibration);  // its derived matrices are a function of the calibration
  strapdown_.restore(s.strapdown);
  diff_.restore(s.differentiator);
  enc_ = s.encoder;
  motion_ = s.motion;
  last_ = s.increment;
  t_last_ = s.t_last;
}

}  // namespace rins::nav
