#pragma once
// The navigation pipeline for one IMU stream: encoder differentiation → sensor compensation →
// strapdown. It takes raw samples one at a time (the log format of docs/DESIGN.md §5).

#include "models/imu_sample.hpp"
#include "nav/compensation.hpp"
#include "nav/strapdown.hpp"
#include "rotation/encoder.hpp"

namespace rins::nav {

class Navigator {
 public:
  /// `initial`: state at the first sample's time; `first`: the initial epoch (its encoder angles
  /// prime the differentiator; its increments are not used).
  Navigator(const NavState& initial, const models::ImuSample& first,
            const models::ImuParameters& calibration, const VerticalChannel& vertical);

  /// Process one raw sample. Throws std::invalid_argument on a non-finite value or on time not
  /// increasing, and then leaves the state unchanged.
  void push(const models::ImuSample& sample);
  /// Whether push() would accept `sample`: every value finite and its time after the last one.
  bool acceptable(const models::ImuSample& sample) const noexcept;
  /// push() without the checks, for a caller that made them (precondition: acceptable(sample)).
  void advance(const models::ImuSample& sample) noexcept;

  const NavState& state() const { return strapdown_.state(); }
  Strapdown& strapdown() { return strapdown_; }
  SensorCompensator& compensator() { return compensator_; }
  const SensorCompensator& compensator() const { return compensator_; }
  const CompensatedIncrement& last_increment() const { return last_; }
  const IntervalMotion& last_motion() const { return motion_; }
  const rotation::EncoderRates& last_encoder() const { return enc_; }
  double last_time() const { return t_last_; }

  /// Everything the pipeline holds: the compensation in force, the mechanization, the encoder
  /// differentiator and the last sample's derived quantities, to save and restore it exactly.
  struct Snapshot {
    models::ImuParameters calibration;
    Strapdown::Snapshot strapdown;
    rotation::EncoderDifferentiator::Snapshot differentiator;
    rotation::EncoderRates encoder;
    IntervalMotion motion;
    CompensatedIncrement increment;
    double t_last = 0.0;
  };
  Snapshot snapshot() const;
  void restore(const Snapshot& s);

 private:
  SensorCompensator compensator_;
  Strapdown strapdown_;
  rotation::EncoderDifferentiator diff_;
  rotation::EncoderRates enc_;
  IntervalMotion motion_;
  CompensatedIncrement last_;
  double t_last_;
};

}  // namespace rins::nav
