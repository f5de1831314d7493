#pragma once
// Binary feature descriptors (ORB, 256 bits): the type the visual front end computes and
// formats/features stores. In the namespace of core/visual, which matches them.
#include <array>
#include <cstdint>

namespace strata::visual {

inline constexpr int kDescriptorBytes = 32;
using Descriptor = std::array<uint8_t, kDescriptorBytes>;

}  // namespace strata::visual
