#pragma once
// PNG pictures of an AO env's state: the phase screen over the aperture, the fibre focal plane with
// the fibre core (or mode field radius) drawn, and the detector image.
#include <string>
#include <vector>

#include "envs/ao/ao_env.hpp"

namespace sapps {

// Writes DIR/phase.png, DIR/focal_plane.png and DIR/detector.png; returns the paths.
std::vector<std::string> render_ao_env(const AoEnv& env, const std::string& dir);

}  // namespace sapps
