// (being written)
#include "myoflow/features/registry.hpp"
namespace myoflow::features {
void register_spectrogram(Registry&) {}
}  // namespace myoflow::features
