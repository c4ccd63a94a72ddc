// (being written)
#include "myoflow/features/registry.hpp"
namespace myoflow::features {
void register_tsd(Registry&) {}
}  // namespace myoflow::features
