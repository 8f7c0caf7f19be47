#include "control/controller.hpp"

#include "control/flat_mirror.hpp"
#include "control/oracle_controller.hpp"
#include "control/shack_hartmann_controller.hpp"
#include "control/spgd_controller.hpp"
#include "core/error.hpp"

namespace sapps {

std::unique_ptr<AoController> make_controller(const std::string& name, const AoSystem& system, uint64_t seed) {
  if (name == "flat") return std::make_unique<FlatMirrorController>();
  if (name == "shack-hartmann") return std::make_unique<ShackHartmannController>(system, seed);
  if (name == "spgd") return std::make_unique<SpgdController>(system, seed);
  if (name == "oracle") return std::make_unique<OracleController>(system);
  if (name == "oracle-action") return std::make_unique<OracleController>(system, true);
  throw ConfigError("controller", "'" + name + "' is not one of flat|shack-hartmann|spgd|oracle|oracle-action");
}

}  // namespace sapps
