// BeamDynamics at run-time size, compiled once (the extern template in beam/beam_dynamics.hpp):
// the simulation's plant and continuous loop and the observers all use this copy.
#include "flexarm/beam/beam_dynamics.hpp"

namespace flexarm {

template class BeamDynamics<double, Eigen::Dynamic>;

}  // namespace flexarm
