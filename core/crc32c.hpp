#pragma once
// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), as iSCSI, TFRecord and TensorBoard's
// event files use it. crc32c("123456789") = 0xE3069283.
#include <cstddef>
#include <cstdint>

namespace sapps {

// `crc` continues an earlier value (0 to start).
uint32_t crc32c(const void* data, size_t size, uint32_t crc = 0);

// TFRecord's masked form of a CRC-32C, stored beside each record's length and data.
inline uint32_t masked_crc32c(uint32_t crc) { return ((crc >> 15) | (crc << 17)) + 0xA282EAD8u; }

}  // namespace sapps
