// RealTimePath compiled once at the run-time size of a configuration (loop/realtime_path.hpp,
// "Build time"); the paper's 20 nodes are src/loop/realtime_path_fixed.cpp.
#include "flexarm/loop/realtime_path_impl.hpp"

namespace flexarm {

template class RealTimePath<Eigen::Dynamic>;

}  // namespace flexarm
