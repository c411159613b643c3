// A closed loop as flight software would run it, with no Python: the spacecraft on a
// Sun-terminator orbit around an Apophis-sized body, the nadir-pointing controller closing the
// loop at 50 Hz, and process noise from a generator the loop owns.
//
//   closed_loop [seconds] [seed]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>

#include "cffdi/control.h"
#include "cffdi/dynamics.h"
#include "cffdi/error.h"

int main(int argc, char** argv) {
  const double duration_s = argc > 1 ? std::atof(argv[1]) : 30.0;
  const unsigned long seed = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 0UL;
  try {
    // Equivalent diameter 340 m at 2600 kg/m^3.
    const double volume = 4.0 / 3.0 * M_PI * std::pow(170.0, 3);
    cffdi::Environment env;
    env.gm_m3_s2 = 6.67430e-11 * 2600.0 * volume;
    env.sun_direction = Eigen::Vector3d::UnitX();
    const cffdi::Dynamics dynamics(cffdi::SpacecraftParams{}, env);
    const cffdi::NadirPointingController controller(dynamics, cffdi::AttitudeGains{});

    // Sun-terminator orbit: the orbit plane is normal to the sun direction.
    const double radius = 1000.0;
    const Eigen::Vector3d p(0.0, radius, 0.0);
    const Eigen::Vector3d v(0.0, 0.0, std::sqrt(env.gm_m3_s2 / radius));
    cffdi::State x = controller.reference(
        cffdi::make_state(p, v, cffdi::quat_identity(), Eigen::Vector3d::Zero()));
    // Start 10 degrees off nadir.
    cffdi::StateTangent offset = cffdi::StateTangent::Zero();
    offset.segment<3>(cffdi::kTangentAttitude) = Eigen::Vector3d(0.1745, 0.0, 0.0);
    x = cffdi::state_plus(x, offset);

    std::mt19937_64 rng(seed);
    cffdi::StateTangent sigma = cffdi::StateTangent::Zero();
    sigma.segment<3>(cffdi::kTangentVelocity).setConstant(1e-5);
    sigma.segment<3>(cffdi::kTangentAttitude).setConstant(1e-5);
    sigma.segment<3>(cffdi::kTangentRate).setConstant(1e-5);

    const double dt = 0.02;
    const int steps = static_cast<int>(std::lround(duration_s / dt));
    std::printf("%8s %14s %12s\n", "t_s", "pointing_deg", "torque_mNm");
    for (int k = 0; k <= steps; ++k) {
      const Eigen::Vector3d u = controller.torque(x);
      if (k % 50 == 0) {
        std::printf("%8.2f %14.5f %12.4f\n", k * dt,
                    cffdi::NadirPointingController::pointing_error(x) * 180.0 / M_PI,
                    1e3 * u.norm());
      }
      x = dynamics.step(x, u, dt, cffdi::sample_process_noise(sigma, rng));
    }
  } catch (const cffdi::InvalidArgument& e) {
    std::fprintf(stderr, "closed_loop: %s\n", e.what());
    return 1;
  }
  return 0;
}
