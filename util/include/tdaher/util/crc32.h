// The CRC-32 (zlib's) that checkpoint files carry, so that a changed byte is refused: the
// learner's (Ddpg::save), the framed checkpoint slots (experiment/checked_file.h) and the learner
// node's version file.
#pragma once

#include <cstdint>
#include <string_view>

namespace tdaher::util {

std::uint32_t crc32_of(std::string_view bytes);

}  // namespace tdaher::util
