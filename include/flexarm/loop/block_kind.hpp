#pragma once
/// @file block_kind.hpp
/// Which observer and which controller a loop runs: the values of observer.type and
/// controller.type once the loader has read them (io/config_loader.hpp), and the selector of
/// RealTimePath's blocks (loop/realtime_path.hpp).

namespace flexarm {

/// observer.type: pde | modal | none.
enum class ObserverKind { Pde, Modal, None };

/// controller.type: none | pds | mpoc | lqg. External is never read from a file: the assembly
/// chooses it for a law that runs inside the plant residual (controller.pds.continuous), where
/// the path only measures and steps the observer.
enum class ControllerKind { None, Pds, Mpoc, Lqg, External };

}  // namespace flexarm
