#pragma once
/// @file block_kind.hpp
/// Which observer and which controller a loop runs: the values of observer.type and
/// controller.type once the loader has read them (io/config_loader.hpp), and the selector of
/// RealTimePath's blocks (loop/realtime_path.hpp).

namespace flexarm {

/// observer.type: pde | modal | none.
enum class ObserverKind { Pde, Modal, None };

/// The controllers of the sampled path, each registered once (docs/architecture.md, "How to add
/// ..."): X(kind, word, (block), settings, member, from_config)
///   kind         its ControllerKind value
///   word         its controller.type word
///   (block)      the block, parenthesised, for the path's size N (it may name N)
///   settings     what the block's configure(settings, T) takes
///   member       where RealTimePathSettings holds those settings
///   from_config  the settings of a SimulationConfig `cfg` (src/loop/assembly.cpp)
/// Expanded into: this enum (in this order), RealTimePath's Controller variant and its settings
/// (loop/realtime_path.hpp), RealTimePath::configure() (loop/realtime_path_impl.hpp),
/// realtime_settings() (src/loop/assembly.cpp) and the words of controller.type
/// (src/io/config/schema.cpp). A block whose constructor takes (Model, operator) gets the
/// controller's model and the path's operator, any other is default-constructed.
#define FLEXARM_CONTROLLERS(X)                                                                  \
  X(None, "none", (OpenLoopController), OpenLoopSettings, open_loop, open_loop_settings(cfg.inputs)) \
  X(Pds, "pds", (PdsController), PdsSettings, pds, cfg.pds)                                    \
  X(Mpoc, "mpoc", (MpocController<double, N>), MpocSettings, mpoc, mpoc_settings(cfg))          \
  X(Lqg, "lqg", (LqgController<double, N>), LqgSettings, lqg, lqg_settings(cfg))

#define FLEXARM_CONTROLLER_KIND(kind, word, block, settings, member, from_config) kind,
/// controller.type: the registered controllers (FLEXARM_CONTROLLERS: none | pds | mpoc | lqg).
/// External is never read from a file: the assembly chooses it for a law that runs inside the
/// plant residual (controller.pds.continuous), where the path only measures and steps the observer.
enum class ControllerKind { FLEXARM_CONTROLLERS(FLEXARM_CONTROLLER_KIND) External };
#undef FLEXARM_CONTROLLER_KIND

namespace detail {
/// The type T of a parenthesised type (T) in a macro argument: unparen<void (T)>::type.
template <typename F>
struct unparen;
template <typename T>
struct unparen<void(T)> {
  using type = T;
};
}  // namespace detail

}  // namespace flexarm
