#pragma once
// A pass of a satellite on a circular low Earth orbit over a ground station, as the station sees it:
// elevation, slant range and the angular rate of the line of sight over time, on a spherical,
// non-rotating Earth. t = 0 is the closest approach (the maximum elevation); the pass is symmetric.
//
//   orbital rate       n = sqrt(μ / (R + H)³)
//   central angle      cos γ(t) = cos γ_min · cos(n t)     (γ_min from the maximum elevation)
//   elevation          tan ε = (cos γ − R/(R+H)) / sin γ
//   slant range        ρ² = R² + (R+H)² − 2 R (R+H) cos γ
//   line-of-sight rate ω = |d û/dt|, û the unit vector from the station to the satellite
// Overhead (ε_max = 90°) at t = 0: ω = n (R+H) / H. The turbulence a beam crosses at altitude h is at
// range h / sin ε, so the line of sight sweeps that layer at ω h / sin ε (the slew's apparent wind).
namespace sapps {

struct LeoPassParams {
  double altitude = 500e3;             // m, H
  double max_elevation = 1.5707963267948966;  // rad, ε at closest approach (π/2: overhead)
  double min_elevation = 0.17453292519943295; // rad, the pass runs while ε >= this (10°)
  double earth_radius = 6371e3;        // m, R
  double mu = 3.986004418e14;          // m³/s², Earth's gravitational parameter
};

class LeoPass {
 public:
  explicit LeoPass(const LeoPassParams& p = {});  // InputError for an orbit or elevations that make no pass

  double elevation(double t) const;      // rad
  double zenith_angle(double t) const { return 1.5707963267948966 - elevation(t); }
  double slant_range(double t) const;    // m
  double slew_rate(double t) const;      // rad/s, the line of sight's angular rate
  // The pass's half duration: ε(±half_duration) = min_elevation.
  double half_duration() const { return half_duration_; }
  double orbital_rate() const { return n_; }
  const LeoPassParams& params() const { return p_; }

 private:
  double central_angle(double t) const;
  void position(double t, double out[3]) const;  // the satellite from the station, m

  LeoPassParams p_;
  double n_ = 0, gamma_min_ = 0, half_duration_ = 0;
};

}  // namespace sapps
