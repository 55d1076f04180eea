// Units and dimensions. The thesis works in mg, mm, ms (force mN, pressure kPa,
// stiffness N/m = mg/ms², damping mg/ms), a coherent system: every unit a model file
// names must be coherent with its system (scale 1), so numbers are never silently
// rescaled. A unit of another scale is an error that says what to write instead.
#pragma once

#include <string>

namespace ossicle {

struct Dimension {
  int mass = 0, length = 0, time = 0;
  bool operator==(const Dimension& o) const {
    return mass == o.mass && length == o.length && time == o.time;
  }
  bool operator!=(const Dimension& o) const { return !(*this == o); }
  Dimension operator*(const Dimension& o) const {
    return {mass + o.mass, length + o.length, time + o.time};
  }
  Dimension operator/(const Dimension& o) const {
    return {mass - o.mass, length - o.length, time - o.time};
  }
  Dimension pow(int n) const { return {mass * n, length * n, time * n}; }
  bool dimensionless() const { return mass == 0 && length == 0 && time == 0; }
  std::string str() const;  // "M L^2 T^-2", or "1"
};

namespace dimensions {
inline constexpr Dimension none{0, 0, 0};
inline constexpr Dimension mass{1, 0, 0};
inline constexpr Dimension length{0, 1, 0};
inline constexpr Dimension time{0, 0, 1};
inline constexpr Dimension force{1, 1, -2};
inline constexpr Dimension energy{1, 2, -2};
inline constexpr Dimension power{1, 2, -3};
inline constexpr Dimension inertia{1, 2, 0};
inline constexpr Dimension acceleration{0, 1, -2};
}  // namespace dimensions

struct Unit {
  Dimension dimension;
  double scale = 1.0;  // relative to the coherent unit of the model's system
};

// Parses "mg*mm^2", "N/m", "mN*mm/rad", "1", "" ... in the given system
// ("mg-mm-ms" or "SI"). Throws std::invalid_argument with a readable reason.
Unit parse_unit(const std::string& text, const std::string& system);

// The error text for a unit that is not coherent, or "" when it is.
std::string coherence_problem(const std::string& text, const Unit& unit, const std::string& system);

}  // namespace ossicle
