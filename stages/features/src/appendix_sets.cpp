// (being written)
#include "myoflow/features/registry.hpp"
namespace myoflow::features {
void register_appendix_sets(Registry&) {}
}  // namespace myoflow::features
