# util: what several rooms share and none owns, below all of them: platform-independent random
# draws (random.h, header-only), the finite check of floats (finite.h, header-only) and the
# checkpoints' CRC-32 (crc32.h, zlib's).
add_library(tdaher_util src/crc32.cc)
add_library(tdaher::util ALIAS tdaher_util)
target_include_directories(tdaher_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_util PRIVATE ZLIB::ZLIB tdaher_warnings)
