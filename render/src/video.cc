#include "tdaher/render/video.h"

extern "C" {
#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/error.h>
#include <libavutil/log.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>
}

namespace tdaher::render {
namespace {

std::string av_message(int code) {
  char buf[AV_ERROR_MAX_STRING_SIZE] = "";
  av_strerror(code, buf, sizeof(buf));
  return buf;
}

void check(int code, const std::string& what) {
  if (code < 0) throw VideoError(what + ": " + av_message(code));
}

// Owners of FFmpeg's objects, freed in reverse order of creation by Impl's member order.
struct OutputDeleter {
  void operator()(AVFormatContext* f) const {
    if (f->pb) avio_closep(&f->pb);
    avformat_free_context(f);
  }
};
struct CodecDeleter {
  void operator()(AVCodecContext* c) const { avcodec_free_context(&c); }
};
struct FrameDeleter {
  void operator()(AVFrame* f) const { av_frame_free(&f); }
};
struct PacketDeleter {
  void operator()(AVPacket* p) const { av_packet_free(&p); }
};
struct ScaleDeleter {
  void operator()(SwsContext* s) const { sws_freeContext(s); }
};

}  // namespace

void check_video_size(int width, int height, int fps) {
  const std::string size = std::to_string(width) + "x" + std::to_string(height);
  if (width <= 0 || height <= 0) throw VideoError("bad video size " + size + ": width and height must be positive");
  if (width % 2 != 0 || height % 2 != 0) {
    throw VideoError("bad video size " + size + ": H.264 in yuv420p needs an even width and height");
  }
  if (fps < 1 || fps > 240) throw VideoError("bad fps " + std::to_string(fps) + ": choose 1 to 240");
}

struct Mp4Writer::Impl {
  std::unique_ptr<AVFormatContext, OutputDeleter> output;
  std::unique_ptr<AVCodecContext, CodecDeleter> codec;
  std::unique_ptr<SwsContext, ScaleDeleter> scale;
  std::unique_ptr<AVFrame, FrameDeleter> frame;
  std::unique_ptr<AVPacket, PacketDeleter> packet;
  AVStream* stream = nullptr;  // owned by `output`
  bool header_written = false;
  bool closed = false;
};

Mp4Writer::Mp4Writer(const std::string& path, int width, int height, int fps, int crf)
    : path_(path), width_(width), height_(height), impl_(std::make_unique<Impl>()) {
  check_video_size(width, height, fps);
  Impl& v = *impl_;
  // libx264 prints its settings and statistics at AV_LOG_INFO on every file; keep warnings and
  // errors (the level is FFmpeg's process-wide one)
  if (av_log_get_level() > AV_LOG_WARNING) av_log_set_level(AV_LOG_WARNING);

  AVFormatContext* output = nullptr;
  check(avformat_alloc_output_context2(&output, nullptr, "mp4", path.c_str()), "cannot make an MP4 muxer");
  v.output.reset(output);

  const AVCodec* h264 = avcodec_find_encoder_by_name("libx264");
  if (!h264) throw VideoError("this FFmpeg has no libx264 encoder (Debian's libavcodec59 has it)");
  v.codec.reset(avcodec_alloc_context3(h264));
  if (!v.codec) throw VideoError("cannot allocate the H.264 encoder");
  AVCodecContext* c = v.codec.get();
  c->width = width;
  c->height = height;
  c->pix_fmt = AV_PIX_FMT_YUV420P;
  c->time_base = AVRational{1, fps};
  c->framerate = AVRational{fps, 1};
  c->gop_size = 2 * fps;
  if (v.output->oformat->flags & AVFMT_GLOBALHEADER) c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
  av_opt_set(c->priv_data, "preset", "veryfast", 0);
  av_opt_set_int(c->priv_data, "crf", crf, 0);
  check(avcodec_open2(c, h264, nullptr), "cannot open the libx264 encoder");

  v.stream = avformat_new_stream(v.output.get(), nullptr);
  if (!v.stream) throw VideoError("cannot add a video stream");
  v.stream->time_base = c->time_base;
  v.stream->avg_frame_rate = c->framerate;
  check(avcodec_parameters_from_context(v.stream->codecpar, c), "cannot copy the encoder parameters");

  const int opened = avio_open(&v.output->pb, path.c_str(), AVIO_FLAG_WRITE);
  if (opened < 0) throw VideoError("cannot write '" + path + "': " + av_message(opened));
  check(avformat_write_header(v.output.get(), nullptr), "cannot write the MP4 header of '" + path + "'");
  v.header_written = true;

  v.scale.reset(sws_getContext(width, height, AV_PIX_FMT_RGB24, width, height, AV_PIX_FMT_YUV420P, SWS_BILINEAR,
                               nullptr, nullptr, nullptr));
  if (!v.scale) throw VideoError("cannot make the RGB -> yuv420p converter");
  v.frame.reset(av_frame_alloc());
  v.packet.reset(av_packet_alloc());
  if (!v.frame || !v.packet) throw VideoError("cannot allocate a frame or packet");
  v.frame->format = AV_PIX_FMT_YUV420P;
  v.frame->width = width;
  v.frame->height = height;
  check(av_frame_get_buffer(v.frame.get(), 0), "cannot allocate the frame buffer");
}

Mp4Writer::~Mp4Writer() {
  try {
    close();
  } catch (const VideoError&) {
    // the caller who wants to see this calls close() itself
  }
}

void Mp4Writer::write_frame(std::span<const std::uint8_t> rgb) {
  Impl& v = *impl_;
  if (v.closed) throw VideoError("'" + path_ + "' is closed");
  const std::size_t expected = static_cast<std::size_t>(width_) * height_ * 3;
  if (rgb.size() != expected) {
    throw VideoError("frame of " + std::to_string(rgb.size()) + " bytes; " + std::to_string(width_) + "x" +
                     std::to_string(height_) + " RGB needs " + std::to_string(expected));
  }
  check(av_frame_make_writable(v.frame.get()), "cannot reuse the frame buffer");
  const std::uint8_t* src[1] = {rgb.data()};
  const int src_stride[1] = {3 * width_};
  sws_scale(v.scale.get(), src, src_stride, 0, height_, v.frame->data, v.frame->linesize);
  v.frame->pts = frames_;
  check(avcodec_send_frame(v.codec.get(), v.frame.get()), "cannot encode frame " + std::to_string(frames_));
  ++frames_;
  drain(false);
}

// Moves every packet the encoder has ready into the file (all of them when flushing).
void Mp4Writer::drain(bool flush) {
  Impl& v = *impl_;
  if (flush) check(avcodec_send_frame(v.codec.get(), nullptr), "cannot flush the encoder");
  for (;;) {
    const int got = avcodec_receive_packet(v.codec.get(), v.packet.get());
    if (got == AVERROR(EAGAIN) || got == AVERROR_EOF) return;
    check(got, "encoder failed");
    av_packet_rescale_ts(v.packet.get(), v.codec->time_base, v.stream->time_base);
    v.packet->stream_index = v.stream->index;
    check(av_interleaved_write_frame(v.output.get(), v.packet.get()), "cannot write to '" + path_ + "'");
  }
}

void Mp4Writer::close() {
  Impl& v = *impl_;
  if (v.closed || !v.header_written) return;
  v.closed = true;
  drain(true);
  check(av_write_trailer(v.output.get()), "cannot write the MP4 trailer of '" + path_ + "'");
  check(avio_closep(&v.output->pb), "cannot close '" + path_ + "'");
}

}  // namespace tdaher::render
