// The CRC-32 (zlib's) that checkpoint files carry, so that a changed byte is refused: the
// learner's (Ddpg::save) and the in-process trainer's (checkpoints/trainer.bin).
#pragma once

#include <cstdint>
#include <string_view>

namespace tdaher::learner {

std::uint32_t crc32_of(std::string_view bytes);

}  // namespace tdaher::learner
