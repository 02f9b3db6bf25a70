// RealTimePath compiled once for the two sizes the library's users take: the run-time size of a
// configuration and the paper's 20 Chebyshev nodes (loop/realtime_path.hpp, "Build time").
#include "flexarm/loop/realtime_path_impl.hpp"

namespace flexarm {

template class RealTimePath<Eigen::Dynamic>;
template class RealTimePath<20>;

}  // namespace flexarm
