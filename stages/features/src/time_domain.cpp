// (being written)
#include "myoflow/features/registry.hpp"
namespace myoflow::features {
void register_time_domain(Registry&) {}
}  // namespace myoflow::features
