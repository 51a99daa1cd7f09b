// H.264 MP4 files written in-process with FFmpeg's libraries (libavformat, libavcodec's libx264
// encoder, libswscale for RGB -> yuv420p).
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>

namespace tdaher::render {

// An odd or non-positive size, a bad fps, no libx264 encoder, a file that cannot be written, an
// encoder or muxer failure: the message says which (with FFmpeg's own text where it has one).
class VideoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws VideoError unless width and height are positive and even (yuv420p halves both) and fps
// is in [1, 240].
void check_video_size(int width, int height, int fps);

class Mp4Writer {
 public:
  // Opens `path` (created or truncated) for width x height frames at `fps`, H.264 (libx264,
  // yuv420p, constant quality `crf`). The file is opened here, so an unwritable path fails before
  // any frame is made. Throws VideoError.
  Mp4Writer(const std::string& path, int width, int height, int fps = 25, int crf = 23);
  // Finishes the file if close() was not called (errors there are dropped; call close() to see them).
  ~Mp4Writer();
  Mp4Writer(const Mp4Writer&) = delete;
  Mp4Writer& operator=(const Mp4Writer&) = delete;

  // Appends one frame: RGB24, top row first, width * height * 3 bytes. Throws VideoError for a
  // frame of another size, after close(), or when encoding fails.
  void write_frame(std::span<const std::uint8_t> rgb);
  // Flushes the encoder, writes the MP4 trailer and closes the file. Throws VideoError.
  void close();

  int frames_written() const { return frames_; }
  const std::string& path() const { return path_; }

 private:
  struct Impl;
  void drain(bool flush);

  std::string path_;
  int width_, height_;
  int frames_ = 0;
  std::unique_ptr<Impl> impl_;
};

}  // namespace tdaher::render
