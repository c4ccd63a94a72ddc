#include "myoflow/filter/sos.hpp"

namespace myoflow::filter {

Sos concat(const Sos& a, const Sos& b) {
  Sos out;
  out.sections.reserve(a.sections.size() + b.sections.size());
  out.sections.insert(out.sections.end(), a.sections.begin(), a.sections.end());
  out.sections.insert(out.sections.end(), b.sections.begin(), b.sections.end());
  return out;
}

}  // namespace myoflow::filter
