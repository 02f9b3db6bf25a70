// RealTimePath at the paper's 20 Chebyshev nodes, compiled once (loop/realtime_path.hpp, "Build
// time"). Its own archive, flexarm_rt, on top of flexarm_rt_core: the simulation runs at run-time
// size and does not compile it (CMakeLists.txt, docs/architecture.md "Build cost").
#include "flexarm/loop/realtime_path_impl.hpp"

namespace flexarm {

template class RealTimePath<20>;

}  // namespace flexarm
