// Smallest possible flexarm user: build a Chebyshev spatial operator and report its size.
// Exit status 0 only if the operator has the requested 12 unknown nodes.
#include <cstdio>
#include <exception>

#include <flexarm/operators/chebyshev_operator.hpp>

int main() {
  try {
    const flexarm::ChebyshevOperator<double> op(1.0, 12);  // beam length 1 m, 12 nodes
    std::printf("flexarm::ChebyshevOperator<double>(1.0, 12): dofs = %d\n", op.dofs());
    return op.dofs() == 12 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "flexarm-embed: %s\n", e.what());
    return 2;
  }
}
